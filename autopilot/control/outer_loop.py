"""Outer (attitude) loop shared by the TSMC and the baseline.

Command filter, outer NDO, virtual control eq. (8) and the NTD on it.

Per step: the command filter turns the target y_d into y_c, y_c'; the outer observer
estimates M1; the virtual control

    x2c_bar = -g1^-1 (k1 e1 + f1 + M1_hat - y_c'),   e1 = x1 - y_c        (8)

is passed through the tracking differentiator, whose outputs are the rate command x2c
and its derivative x2c' (no analytic differentiation anywhere).

Two optional first-order low-passes (not in the paper; a time constant of 0 turns each
off and leaves the paper's law): on x2c_bar before the NTD, and on x2c' before it enters
the inner law (its ``u1``). On sensors and the EKF the estimate noise that reaches
x2c_bar through k1 and the outer observer is differentiated by the NTD, and the
differentiated noise goes straight into the surface commands.

Command-filtered backstepping (optional, not in the paper; Farrell, Polycarpou, Sharma &
Dong, IEEE TAC 54(6), 2009): with ``xf_wn > 0`` the (low-passed) virtual control passes a
second-order filter with magnitude and rate limits (``limited_filter_kernel``) before the
NTD, and x2c' comes from that filter or from the NTD on its output (``xf_dot_source``).
With ``compensate`` the compensating signal

    xi' = -k1 xi + g1 (x2c - x2c_bar)

is integrated (exactly for ``g1 (x2c - x2c_bar)`` held over the step): what the filters
took off the virtual control, carried into e1. The compensated error ``e1 - xi`` is then
what the law feeds back through g1 (``new.xi``; the baseline's cross term ``-g1^T e1``).
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.command_filter import command_filter_kernel, limited_filter_kernel
from autopilot.control.disturbance_observer import ndo_kernel, observer_shape
from autopilot.control.layout import (
    X2CDOT_FILTER,
    ControlGains,
    ControlInput,
    ControlOutput,
    ControlState,
    FloatArray,
    state_record,
)
from autopilot.control.linalg3 import invert3, matvec3
from autopilot.control.tracking_differentiator import ntd_kernel


@numba.njit(cache=True, inline="always")
def low_pass(prev: FloatArray, x: FloatArray, dt_s: float, tau_s: float) -> FloatArray:
    """One step of ``tau y' = x - y`` (exact for a held input); ``tau_s = 0`` returns ``x``.

    Parameters
    ----------
    prev : numpy.ndarray
        (3,) previous output.
    x : numpy.ndarray
        (3,) input over the step.
    dt_s : float
        Step, s.
    tau_s : float
        Time constant, s (0: no filter).

    Returns
    -------
    numpy.ndarray
        (3,) new output; ``x`` itself when off (the callers never write it).
    """
    if tau_s <= 0.0:
        return x
    return prev + (1.0 - np.exp(-dt_s / tau_s)) * (x - prev)  # type: ignore[no-any-return]  # ndarray arithmetic


@numba.njit(cache=True, inline="always")
def compensating_signal(
    xi: FloatArray, drive: FloatArray, k1: FloatArray, dt_s: float
) -> FloatArray:
    """One exact step of ``xi' = -k1 xi + drive`` with ``drive`` held over it.

    Parameters
    ----------
    xi : numpy.ndarray
        (3,) compensating signal, rad.
    drive : numpy.ndarray
        (3,) ``g1 (x2c - x2c_bar)``, rad/s.
    k1 : numpy.ndarray
        (3,) outer-loop gain, 1/s (> 0).
    dt_s : float
        Step, s.

    Returns
    -------
    numpy.ndarray
        (3,) new xi, rad.
    """
    decay = np.exp(-k1 * dt_s)
    return decay * xi + (1.0 - decay) / k1 * drive


@numba.njit(cache=True, inline="always")
def outer_loop_kernel(
    st: ControlState,
    i: ControlInput,
    dt_s: float,
    g: ControlGains,
    f1: FloatArray,
    g1: FloatArray,
    new: ControlState,
    o: ControlOutput,
) -> None:
    """Run the outer loop; write its state into ``new`` and its signals into ``o``.

    Parameters
    ----------
    st : ControlState
        Controller state, read only.
    i : ControlInput
        Controller input.
    dt_s : float
        Control step, s.
    g : ControlGains
        Gains.
    f1, g1 : numpy.ndarray
        (3,) rad/s and (3, 3): onboard-model terms at this step.
    new, o : ControlState, ControlOutput
        Written: ``y_c .. z1``, ``vc_filt``, ``x2c_dot_filt``, ``xf``, ``xf_dot`` and
        ``xi`` of the new state and
        ``y_c .. x2c_dot`` of the output (``x2c_dot`` after its low-pass: what the law uses).
    """
    x1 = i.x1
    x2 = i.x2
    y_c, yc_dot = command_filter_kernel(st.y_c, st.y_c_dot, i.target, dt_s, g.cf_wn, g.cf_zeta)
    e1 = o.e1  # x1 - y_c, written into the output
    for j in range(3):
        e1[j] = x1[j] - y_c[j]
    known1 = np.empty(3)  # f1 + g1 x2
    for j in range(3):
        known1[j] = f1[j] + (g1[j, 0] * x2[0] + g1[j, 1] * x2[1] + g1[j, 2] * x2[2])
    z1_new, m1_hat, _ = ndo_kernel(st.z1, x1, known1, dt_s, g.l1)
    g1_inv = invert3(g1)
    k1 = g.k1
    demand = (  # k1 e1 + f1 + M1_hat - y_c', element by element
        k1[0] * e1[0] + f1[0] + m1_hat[0] - yc_dot[0],
        k1[1] * e1[1] + f1[1] + m1_hat[1] - yc_dot[1],
        k1[2] * e1[2] + f1[2] + m1_hat[2] - yc_dot[2],
    )
    x2c_bar = np.empty(3)  # -g1^-1 demand
    for j in range(3):
        x2c_bar[j] = -(
            g1_inv[j, 0] * demand[0] + g1_inv[j, 1] * demand[1] + g1_inv[j, 2] * demand[2]
        )
    vc = low_pass(st.vc_filt, x2c_bar, dt_s, g.vc_tau)
    ntd_in = vc
    if g.xf_wn > 0.0:
        xf, xf_dot = limited_filter_kernel(
            st.xf, st.xf_dot, vc, dt_s, g.xf_wn, g.xf_zeta, g.xf_rate, g.xf_limit
        )
        new.xf[:], new.xf_dot[:] = xf, xf_dot
        ntd_in = xf
    else:
        new.xf[:], new.xf_dot[:] = st.xf, st.xf_dot
    y1, y2 = ntd_kernel(
        st.x2c,
        st.x2c_dot,
        ntd_in,
        dt_s,
        g.ntd_gamma,
        g.ntd_delta,
        g.ntd_substeps,
        g.ntd_damping,
    )
    if g.xf_wn > 0.0 and g.xf_dot_source == X2CDOT_FILTER:
        y1, y2 = new.xf.copy(), new.xf_dot.copy()
    if g.compensate == 1:
        new.xi[:] = compensating_signal(st.xi, matvec3(g1, y1 - x2c_bar), g.k1, dt_s)
    else:
        new.xi[:] = st.xi
    new.y_c[:], new.y_c_dot[:] = y_c, yc_dot
    y2_law = low_pass(st.x2c_dot_filt, y2, dt_s, g.x2c_dot_tau)
    new.x2c[:], new.x2c_dot[:] = y1, y2
    new.vc_filt[:], new.x2c_dot_filt[:] = vc, y2_law
    new.z1[:] = z1_new
    o.y_c[:], o.y_c_dot[:] = y_c, yc_dot
    o.m1_hat[:], o.x2c_bar[:] = m1_hat, x2c_bar
    o.x2c[:], o.x2c_dot[:] = y1, y2_law


@numba.njit(cache=True)
def initial_common_state(
    i: ControlInput,
    g: ControlGains,
    f1: FloatArray,
    g1: FloatArray,
    f2: FloatArray,
    g2: FloatArray,
    n_state: int,
) -> FloatArray:
    """Return a state for engaging the controller in steady flight (bumpless).

    The command filter starts at the current x1 at rest, the NTD at the current rates at
    rest, and the observers at the estimates a steady condition implies
    (``x1' = 0``, ``x2' = 0``): ``M1_hat = -(f1 + g1 x2)``, ``M2_hat = -(f2 + g2 u)``
    with the ACTUAL deflections ``u`` (the M2_hat low-pass at that estimate, the inner-loop
    feedback filter at x1, x2 at rest). Then u1 equals the current deflection and the
    first command does not jump. Every other entry is zero.

    Parameters
    ----------
    i : ControlInput
        Controller input at engagement.
    g : ControlGains
        Gains.
    f1, g1, f2, g2 : numpy.ndarray
        Onboard-model terms at ``i``.
    n_state : int
        Length of the state vector (N_STATE_TSMC or N_STATE_BASELINE).

    Returns
    -------
    numpy.ndarray
        (n_state,) state vector, layout of :class:`~autopilot.control.layout.ControlState`.
    """
    state = np.zeros(n_state)
    st = state_record(state)
    x1 = i.x1.copy()
    x2 = i.x2.copy()
    st.y_c[:] = x1
    st.x2c[:] = x2
    st.vc_filt[:] = x2
    st.xf[:] = x2
    st.cmd_prev[:] = i.surfaces
    st.fb_x1[:] = x1
    st.fb_x2[:] = x2
    p1, _ = observer_shape(x1, g.l1)
    p2, _ = observer_shape(x2, g.l2)
    st.z1[:] = -(f1 + matvec3(g1, x2)) - p1
    st.z2[:] = -(f2 + matvec3(g2, i.surfaces.copy())) - p2
    st.m2_filt[:] = -(f2 + matvec3(g2, i.surfaces.copy()))
    return state
