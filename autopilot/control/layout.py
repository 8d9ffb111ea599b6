"""The attitude controllers' records and the one flat-array layout of each of them.

Inside the numba kernels every value is read by name from a ``NamedTuple`` record:
:class:`ControlInput` (estimate, target, actual surfaces), :class:`ControlState` (the
controller's memory), :class:`ControlGains`, :class:`OnboardModel` and
:class:`ControlOutput` (command and diagnostics). A compiled call that receives records
pays microseconds to unbox them, so the per-step entry points take flat float64 vectors
and rebuild the records inside compiled code with the ``*_record`` functions below, where
that costs nothing (the array fields are views: writing one writes the vector). The
``IN_*``, ``ST_*``, ``GN_*`` and ``OUT_*`` constants, and the field order of
:class:`OnboardModel`, are the layouts, defined here only; the kernels never index with
them, they read the records.

Every ``*_record`` function is compiled for the kernels and also plain Python
(``*_record.py_func``, exported as ``*_view``) for readers outside them, for example
``output_view(flight_output.diagnostics).m1_hat``. The output view also reads a stack
of logged outputs, shape (n, N_OUTPUT): each field is then (n, 3).

Axis orders used everywhere: ``x1 = [alpha, beta, phi]`` (rad),
``x2 = [p, q, r]`` (rad/s, body FRD), surfaces ``u = [elevator, aileron, rudder]``
(rad; positive elevator trailing edge down, positive aileron gives a negative roll
moment, positive rudder gives a negative yaw moment).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# ---------------------------------------------------------------- input vector layout
IN_ALPHA, IN_BETA, IN_PHI, IN_THETA, IN_PSI = 0, 1, 2, 3, 4  #: rad
IN_P, IN_Q, IN_R = 5, 6, 7  #: rad/s
IN_X1 = slice(IN_ALPHA, IN_PHI + 1)  #: alpha, beta, phi, rad
IN_X2 = slice(IN_P, IN_R + 1)  #: p, q, r, rad/s
IN_AIRSPEED, IN_QBAR, IN_THROTTLE = 8, 9, 10
IN_TARGET = slice(11, 14)  #: alpha, beta, phi targets, rad
IN_SURFACE = slice(14, 17)  #: modelled actual elevator, aileron, rudder, rad
N_INPUT = 17

# ---------------------------------------------------------------- state vector layout
ST_YC = slice(0, 3)  #: command-filter output y_c, rad
ST_YC_DOT = slice(3, 6)  #: command-filter rate, rad/s
ST_NTD_Y1 = slice(6, 9)  #: NTD tracking signal x2c, rad/s
ST_NTD_Y2 = slice(9, 12)  #: NTD derivative signal dx2c/dt, rad/s^2
ST_Z1 = slice(12, 15)  #: outer NDO internal state z1, rad/s
ST_Z2 = slice(15, 18)  #: inner NDO internal state z2, rad/s^2
ST_VC_FILT = slice(18, 21)  #: low-passed virtual control (NTD input), rad/s
ST_X2CDOT_FILT = slice(21, 24)  #: low-passed NTD derivative (into the law), rad/s^2
ST_CMD_PREV = slice(24, 27)  #: previous (rate-limited) surface command, rad
ST_XF = slice(27, 30)  #: limited command filter on the virtual control: output, rad/s
ST_XF_DOT = slice(30, 33)  #: its rate, rad/s^2
ST_XI = slice(33, 36)  #: compensating signal xi of the filtered virtual control, rad
ST_NU = slice(36, 39)  #: reaching-law integral nu (u2 = -g2^-1 nu), rad/s^2
ST_E2_PREV = slice(39, 42)  #: previous e2 for the measured e2-dot, rad/s
ST_E2DOT_FILT = slice(42, 45)  #: low-passed measured e2-dot, rad/s^2
ST_FB_X1 = slice(45, 48)  #: inner-loop feedback filter: alpha, beta, phi, rad
ST_FB_X1_DOT = slice(48, 51)  #: its rate, rad/s
ST_FB_X2 = slice(51, 54)  #: inner-loop feedback filter: p, q, r, rad/s
ST_FB_X2_DOT = slice(54, 57)  #: its rate, rad/s^2
ST_M2_FILT = slice(57, 60)  #: low-passed inner observer estimate M2_hat, rad/s^2
N_STATE_TSMC = 60
#: the baseline's state has every slot; its TSMC ones (ST_NU .. ST_E2DOT_FILT) stay put
N_STATE_BASELINE = 60

# ---------------------------------------------------------------- gains vector layout
GN_K1, GN_K2, GN_K3, GN_A = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
GN_RHO1, GN_RHO2 = 12, 13
GN_NTD_GAMMA, GN_NTD_DELTA, GN_NTD_SUBSTEPS = 14, 15, 16
GN_L1, GN_L2 = 17, 18
GN_CF_WN, GN_CF_ZETA = 19, 20
GN_E2DOT_SOURCE, GN_E2DOT_TAU = 21, 22
GN_LIMIT = slice(23, 26)  #: elevator, aileron, rudder position limits, rad
GN_RATE_GAP = slice(26, 29)  #: TSMC: command-to-deflection gap of rate saturation, rad
GN_NTD_DAMPING = 29  #: boundary-layer damping ratio of the NTD (0: the paper's law)
GN_VC_TAU = 30  #: low-pass time constant on the virtual control before the NTD, s (0: off)
GN_X2CDOT_TAU = 31  #: low-pass time constant on x2c' entering the law, s (0: off)
GN_CMD_RATE = slice(32, 35)  #: software rate limit of the commands, rad/s (inf: off)
GN_XF_WN = 35  #: limited command filter on the virtual control, wn, rad/s (0: off)
GN_XF_ZETA = 36  #: its damping ratio
GN_XF_RATE = slice(37, 40)  #: its rate limits [p, q, r], rad/s^2 (inf: none)
GN_XF_LIMIT = slice(40, 43)  #: its magnitude limits [p, q, r], rad/s (inf: none)
GN_XF_DOT_SOURCE = 43  #: where x2c' comes from: X2CDOT_NTD or X2CDOT_FILTER
GN_COMPENSATE = 44  #: 1.0: compensated tracking error e1 - xi, 0.0: off
GN_FB_WN = 45  #: inner-loop feedback low-pass (rates, and angles in f2), wn, rad/s (0: off)
GN_FB_ZETA = 46  #: its damping ratio, (0, 1)
GN_FB_ANGLES = 47  #: 1.0: alpha, beta, phi entering f2 and g2 filtered too, 0.0: rates only
GN_M2_TAU = 48  #: low-pass on the inner observer's M2_hat into the law, s (0: off)
N_GAINS = 49
E2DOT_MODEL, E2DOT_MEASURED = 0, 1  #: values of ``ControlGains.e2dot_source``
X2CDOT_NTD, X2CDOT_FILTER = 0, 1  #: values of ``ControlGains.xf_dot_source``

# ---------------------------------------------------------------- model vector layout
N_MODEL = 12  #: the fields of :class:`OnboardModel`, in order

# ---------------------------------------------------------------- output vector layout
OUT_CMD = slice(0, 3)  #: elevator, aileron, rudder commands, rad (saturated)
OUT_YC, OUT_YC_DOT = slice(3, 6), slice(6, 9)
OUT_E1, OUT_E2, OUT_E2DOT, OUT_S = slice(9, 12), slice(12, 15), slice(15, 18), slice(18, 21)
OUT_M1, OUT_M2 = slice(21, 24), slice(24, 27)
OUT_U1, OUT_U2 = slice(27, 30), slice(30, 33)
OUT_X2C_BAR, OUT_X2C, OUT_X2C_DOT = slice(33, 36), slice(36, 39), slice(39, 42)
OUT_VALID = slice(42, 43)  #: 1.0 if every computed quantity was finite, else 0.0
N_OUTPUT = 43


class ControlInput(NamedTuple):
    """What one control step reads: the estimate, the target and the actual surfaces."""

    x1: FloatArray  #: (3,) [alpha, beta, phi], rad
    theta: float  #: pitch angle, rad
    psi: float  #: heading, rad
    x2: FloatArray  #: (3,) body rates [p, q, r], rad/s
    airspeed: float  #: true airspeed, m/s, > 0
    qbar: float  #: dynamic pressure, Pa
    throttle: float  #: throttle, 0..1
    target: FloatArray  #: (3,) target y_d [alpha, beta, phi], rad
    surfaces: FloatArray  #: (3,) modelled/measured ACTUAL [elevator, aileron, rudder], rad


class ControlState(NamedTuple):
    """The controller's memory between steps ((3,) arrays; the baseline leaves nu .. unused)."""

    y_c: FloatArray  #: command-filter output, rad
    y_c_dot: FloatArray  #: command-filter rate, rad/s
    x2c: FloatArray  #: NTD tracking signal (filtered virtual control), rad/s
    x2c_dot: FloatArray  #: NTD derivative signal, rad/s^2
    z1: FloatArray  #: outer NDO internal state, rad/s
    z2: FloatArray  #: inner NDO internal state, rad/s^2
    vc_filt: FloatArray  #: low-passed virtual control, rad/s (= x2c_bar when off)
    x2c_dot_filt: FloatArray  #: low-passed x2c', rad/s^2 (= x2c' when off)
    cmd_prev: FloatArray  #: previous surface command, rad
    xf: FloatArray  #: limited command filter on the virtual control, rad/s (0 when off)
    xf_dot: FloatArray  #: its rate, rad/s^2
    xi: FloatArray  #: compensating signal of the filtered virtual control, rad (0 when off)
    nu: FloatArray  #: TSMC: reaching-law integral, u2 = -g2^-1 nu, rad/s^2
    e2_prev: FloatArray  #: TSMC: previous e2 (measured e2-dot source), rad/s
    e2_dot_filtered: FloatArray  #: TSMC: low-passed measured e2-dot, rad/s^2
    fb_x1: FloatArray  #: inner-loop feedback filter, alpha/beta/phi, rad (= x1 when off)
    fb_x1_dot: FloatArray  #: its rate, rad/s
    fb_x2: FloatArray  #: inner-loop feedback filter, p/q/r, rad/s (= x2 when off)
    fb_x2_dot: FloatArray  #: its rate, rad/s^2
    m2_filt: FloatArray  #: low-passed M2_hat, rad/s^2 (= M2_hat when off)


class ControlGains(NamedTuple):
    """The packed gains of either controller (the baseline leaves the TSMC's at 0)."""

    k1: FloatArray  #: (3,) outer-loop gain, 1/s
    k2: FloatArray  #: (3,) inner-loop / linear reaching gain, 1/s^2
    k3: FloatArray  #: (3,) TSMC switching gain, rad/s^3
    a: FloatArray  #: (3,) TSMC surface coefficient of eq. (11)
    rho1: float  #: TSMC exponent numerator (odd)
    rho2: float  #: TSMC exponent denominator (odd)
    ntd_gamma: float  #: NTD acceleration bound, rad/s^3
    ntd_delta: float  #: NTD boundary layer, rad/s
    ntd_substeps: int  #: NTD integration sub-steps per control step
    l1: float  #: outer observer gain scale c1, 1/s
    l2: float  #: inner observer gain scale c2, 1/s
    cf_wn: float  #: command-filter natural frequency, rad/s
    cf_zeta: float  #: command-filter damping ratio
    e2dot_source: int  #: TSMC: E2DOT_MODEL or E2DOT_MEASURED
    e2dot_tau: float  #: TSMC: low-pass time constant of the measured e2-dot, s
    limits: FloatArray  #: (3,) surface position limits, rad
    rate_gap: FloatArray  #: (3,) TSMC: command-to-deflection gap of rate saturation, rad
    ntd_damping: float  #: NTD boundary-layer damping ratio
    vc_tau: float  #: low-pass on the virtual control before the NTD, s (0: off)
    x2c_dot_tau: float  #: low-pass on x2c' entering the law, s (0: off)
    cmd_rate: FloatArray  #: (3,) software command rate limit, rad/s (inf: off)
    xf_wn: float  #: limited command filter on the virtual control, wn, rad/s (0: off)
    xf_zeta: float  #: its damping ratio, (0, 1)
    xf_rate: FloatArray  #: (3,) its rate limits, rad/s^2 (inf: none)
    xf_limit: FloatArray  #: (3,) its magnitude limits, rad/s (inf: none)
    xf_dot_source: int  #: X2CDOT_NTD (the NTD differentiates the filter's output) or X2CDOT_FILTER
    compensate: int  #: 1: the compensated tracking error e1 - xi (Farrell et al. 2009), 0: off
    fb_wn: float  #: inner-loop feedback low-pass wn, rad/s (0: off)
    fb_zeta: float  #: its damping ratio, (0, 1)
    fb_angles: int  #: 1: alpha, beta, phi in f2 and g2 filtered too, 0: the rates only
    m2_tau: float  #: low-pass on M2_hat into the law, s (0: off)


class OnboardModel(NamedTuple):
    """Mass properties, geometry and engine estimate of the onboard model (SI)."""

    mass_kg: float  #: aircraft mass, kg
    xcg_frac_mac: float  #: c.g. position, fraction of mean chord
    ixx_kg_m2: float  #: roll inertia, kg m^2
    iyy_kg_m2: float  #: pitch inertia, kg m^2
    izz_kg_m2: float  #: yaw inertia, kg m^2
    ixz_kg_m2: float  #: product of inertia (J has -Ixz off-diagonal), kg m^2
    engine_momentum_kg_m2_s: float  #: engine angular momentum along +x body, kg m^2/s
    wing_area_m2: float  #: reference area S, m^2
    span_m: float  #: wing span b, m
    chord_m: float  #: mean aerodynamic chord c-bar, m
    gravity_m_s2: float  #: gravitational acceleration, m/s^2
    thrust_per_throttle_n: float  #: onboard thrust estimate T = k * throttle, N


class ControlOutput(NamedTuple):
    """The surface command of one step and its diagnostics ((3,) arrays)."""

    command: FloatArray  #: [elevator, aileron, rudder] command, rad (saturated)
    y_c: FloatArray  #: filtered command y_c, rad
    y_c_dot: FloatArray  #: its rate, rad/s
    e1: FloatArray  #: outer tracking error x1 - y_c, rad
    e2: FloatArray  #: inner tracking error x2 - x2c, rad/s
    e2_dot: FloatArray  #: e2-dot used by eq. (11)/(14), rad/s^2
    s: FloatArray  #: sliding surface S of eq. (11), rad/s (zero for the baseline)
    m1_hat: FloatArray  #: outer disturbance estimate, rad/s
    m2_hat: FloatArray  #: inner disturbance estimate, rad/s^2
    u1: FloatArray  #: equivalent part of the surface command, rad
    u2: FloatArray  #: reaching-law part of the surface command, rad
    x2c_bar: FloatArray  #: virtual control of eq. (8), rad/s
    x2c: FloatArray  #: NTD-filtered virtual control, rad/s
    x2c_dot: FloatArray  #: its NTD derivative, rad/s^2
    valid: FloatArray  #: (1,) 1.0 if every value was finite, else 0.0 (the command held)


# ---------------------------------------------------------------- packing (Python side)
Vector3 = FloatArray | tuple[float, float, float]  #: a (3,) array or three floats


def _values(v: Vector3) -> Sequence[float]:
    """An array's values as Python floats (cheaper to pack than numpy scalars)."""
    return v.tolist() if isinstance(v, np.ndarray) else v


def pack_input(
    x1: Vector3,
    theta: float,
    psi: float,
    x2: FloatArray,
    airspeed: float,
    qbar: float,
    throttle: float,
    target: Vector3,
    surfaces: FloatArray,
) -> FloatArray:
    """The flat input vector of a :class:`ControlInput`'s fields, in order.

    ``pack_input(*record)`` packs a record.

    Parameters
    ----------
    x1 : Vector3
        (3,) ``[alpha, beta, phi]``, rad.
    theta, psi : float
        Pitch and heading, rad.
    x2 : FloatArray
        (3,) body rates ``[p, q, r]``, rad/s, FRD.
    airspeed : float
        True airspeed, m/s (> 0).
    qbar : float
        Dynamic pressure, Pa.
    throttle : float
        Throttle, fraction 0..1.
    target : Vector3
        (3,) target ``[alpha, beta, phi]``, rad.
    surfaces : FloatArray
        (3,) actual ``[elevator, aileron, rudder]`` deflections, rad.

    Returns
    -------
    FloatArray
        (N_INPUT,) layout ``IN_*``.
    """
    # The IN_* fields are contiguous in this order; one array call is cheaper per step
    # than writing each slice into an empty one.
    inp = np.array(
        (
            *_values(x1),
            theta,
            psi,
            *_values(x2),
            airspeed,
            qbar,
            throttle,
            *_values(target),
            *_values(surfaces),
        ),
        dtype=np.float64,
    )
    if inp.shape != (N_INPUT,):
        raise ValueError(f"an input record has {N_INPUT} values, got {inp.shape}")
    return inp


def pack_gains(g: ControlGains) -> FloatArray:
    """The flat gains vector of a :class:`ControlGains`, read-only.

    Parameters
    ----------
    g : ControlGains
        The gains record (units in its field comments).

    Returns
    -------
    FloatArray
        (N_GAINS,) layout ``GN_*``; not writeable.
    """
    packed = np.zeros(N_GAINS)
    packed[GN_K1], packed[GN_K2], packed[GN_K3], packed[GN_A] = g.k1, g.k2, g.k3, g.a
    packed[GN_RHO1], packed[GN_RHO2] = g.rho1, g.rho2
    packed[GN_NTD_GAMMA], packed[GN_NTD_DELTA] = g.ntd_gamma, g.ntd_delta
    packed[GN_NTD_SUBSTEPS] = g.ntd_substeps
    packed[GN_L1], packed[GN_L2] = g.l1, g.l2
    packed[GN_CF_WN], packed[GN_CF_ZETA] = g.cf_wn, g.cf_zeta
    packed[GN_E2DOT_SOURCE], packed[GN_E2DOT_TAU] = g.e2dot_source, g.e2dot_tau
    packed[GN_LIMIT], packed[GN_RATE_GAP] = g.limits, g.rate_gap
    packed[GN_NTD_DAMPING] = g.ntd_damping
    packed[GN_VC_TAU], packed[GN_X2CDOT_TAU] = g.vc_tau, g.x2c_dot_tau
    packed[GN_CMD_RATE] = g.cmd_rate
    packed[GN_XF_WN], packed[GN_XF_ZETA] = g.xf_wn, g.xf_zeta
    packed[GN_XF_RATE], packed[GN_XF_LIMIT] = g.xf_rate, g.xf_limit
    packed[GN_XF_DOT_SOURCE], packed[GN_COMPENSATE] = g.xf_dot_source, g.compensate
    packed[GN_FB_WN], packed[GN_FB_ZETA] = g.fb_wn, g.fb_zeta
    packed[GN_FB_ANGLES], packed[GN_M2_TAU] = g.fb_angles, g.m2_tau
    packed.setflags(write=False)
    return packed


def pack_model(m: OnboardModel) -> FloatArray:
    """The flat model vector of an :class:`OnboardModel`, read-only.

    Parameters
    ----------
    m : OnboardModel
        Mass properties, geometry and thrust estimate, SI.

    Returns
    -------
    FloatArray
        (N_MODEL,) the fields in declaration order; not writeable.
    """
    packed = np.array(m, dtype=np.float64)
    packed.setflags(write=False)
    return packed


# ---------------------------------------------------------------- records of flat vectors
@numba.njit(cache=True, inline="always")
def input_record(inp: FloatArray) -> ControlInput:
    """The :class:`ControlInput` of a flat input vector (array fields are views).

    Parameters
    ----------
    inp : FloatArray
        (N_INPUT,) layout ``IN_*``.

    Returns
    -------
    ControlInput
        The record, SI and rad.
    """
    return ControlInput(
        inp[IN_X1],
        inp[IN_THETA],
        inp[IN_PSI],
        inp[IN_X2],
        inp[IN_AIRSPEED],
        inp[IN_QBAR],
        inp[IN_THROTTLE],
        inp[IN_TARGET],
        inp[IN_SURFACE],
    )


@numba.njit(cache=True, inline="always")
def state_record(state: FloatArray) -> ControlState:
    """The :class:`ControlState` of a flat state vector (views; TSMC fields empty if short).

    Parameters
    ----------
    state : FloatArray
        (N_STATE_TSMC,) or (N_STATE_BASELINE,) layout ``ST_*``.

    Returns
    -------
    ControlState
        The record; writing a field writes ``state``.
    """
    return ControlState(
        state[ST_YC],
        state[ST_YC_DOT],
        state[ST_NTD_Y1],
        state[ST_NTD_Y2],
        state[ST_Z1],
        state[ST_Z2],
        state[ST_VC_FILT],
        state[ST_X2CDOT_FILT],
        state[ST_CMD_PREV],
        state[ST_XF],
        state[ST_XF_DOT],
        state[ST_XI],
        state[ST_NU],
        state[ST_E2_PREV],
        state[ST_E2DOT_FILT],
        state[ST_FB_X1],
        state[ST_FB_X1_DOT],
        state[ST_FB_X2],
        state[ST_FB_X2_DOT],
        state[ST_M2_FILT],
    )


@numba.njit(cache=True, inline="always")
def gains_record(gains: FloatArray) -> ControlGains:
    """The :class:`ControlGains` of a flat gains vector (array fields are views).

    Parameters
    ----------
    gains : FloatArray
        (N_GAINS,) layout ``GN_*``.

    Returns
    -------
    ControlGains
        The record (integer fields converted back to int).
    """
    return ControlGains(
        gains[GN_K1],
        gains[GN_K2],
        gains[GN_K3],
        gains[GN_A],
        gains[GN_RHO1],
        gains[GN_RHO2],
        gains[GN_NTD_GAMMA],
        gains[GN_NTD_DELTA],
        int(gains[GN_NTD_SUBSTEPS]),
        gains[GN_L1],
        gains[GN_L2],
        gains[GN_CF_WN],
        gains[GN_CF_ZETA],
        int(gains[GN_E2DOT_SOURCE]),
        gains[GN_E2DOT_TAU],
        gains[GN_LIMIT],
        gains[GN_RATE_GAP],
        gains[GN_NTD_DAMPING],
        gains[GN_VC_TAU],
        gains[GN_X2CDOT_TAU],
        gains[GN_CMD_RATE],
        gains[GN_XF_WN],
        gains[GN_XF_ZETA],
        gains[GN_XF_RATE],
        gains[GN_XF_LIMIT],
        int(gains[GN_XF_DOT_SOURCE]),
        int(gains[GN_COMPENSATE]),
        gains[GN_FB_WN],
        gains[GN_FB_ZETA],
        int(gains[GN_FB_ANGLES]),
        gains[GN_M2_TAU],
    )


@numba.njit(cache=True, inline="always")
def model_record(model: FloatArray) -> OnboardModel:
    """The :class:`OnboardModel` of a flat model vector.

    Parameters
    ----------
    model : FloatArray
        (N_MODEL,) fields of :class:`OnboardModel` in order.

    Returns
    -------
    OnboardModel
        The record, SI.
    """
    return OnboardModel(
        model[0],
        model[1],
        model[2],
        model[3],
        model[4],
        model[5],
        model[6],
        model[7],
        model[8],
        model[9],
        model[10],
        model[11],
    )


@numba.njit(cache=True, inline="always")
def output_record(out: FloatArray) -> ControlOutput:
    """The :class:`ControlOutput` of a flat output vector, or of a stack (n, N_OUTPUT).

    Parameters
    ----------
    out : FloatArray
        (N_OUTPUT,) or (n, N_OUTPUT), layout ``OUT_*``.

    Returns
    -------
    ControlOutput
        The record; each field a view of shape (3,) (or (n, 3); ``valid`` (1,) or (n, 1)).
    """
    return ControlOutput(
        out[..., OUT_CMD],
        out[..., OUT_YC],
        out[..., OUT_YC_DOT],
        out[..., OUT_E1],
        out[..., OUT_E2],
        out[..., OUT_E2DOT],
        out[..., OUT_S],
        out[..., OUT_M1],
        out[..., OUT_M2],
        out[..., OUT_U1],
        out[..., OUT_U2],
        out[..., OUT_X2C_BAR],
        out[..., OUT_X2C],
        out[..., OUT_X2C_DOT],
        out[..., OUT_VALID],
    )


#: The same records read in plain Python (no compilation, numpy views).
# (without the JIT, NUMBA_DISABLE_JIT=1, the records are plain functions already)
input_view = getattr(input_record, "py_func", input_record)
state_view = getattr(state_record, "py_func", state_record)
gains_view = getattr(gains_record, "py_func", gains_record)
model_view = getattr(model_record, "py_func", model_record)
output_view = getattr(output_record, "py_func", output_record)
