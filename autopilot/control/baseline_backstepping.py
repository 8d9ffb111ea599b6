"""NDO-based filtering backstepping baseline (the kind of the paper's ref. [18]).

Same outer loop (command filter, outer NDO, virtual control eq. (8), NTD), same inner
NDO and the same gains k1, k2, L1, L2 as the TSMC; the inner law is plain backstepping

    u = g2^-1 (x2c' - k2 e2 - f2 - M2_hat - g1^T e1)

where ``-g1^T e1`` cancels the cross term ``e1^T g1 e2`` of ``V = (|e1|^2 + |e2|^2)/2``.
With ``[control.smoothing] compensated_tracking`` (Farrell et al. 2009) the cross term is
``-g1^T (e1 - xi)``, the compensated error of ``outer_loop.py`` (xi is 0 when off).
The optional inner-loop feedback low-passes (``inner_feedback.py``) act as in the TSMC.
The command is clipped at the surface limits (there is no integrator to wind up) and,
as the TSMC's, optionally rate limited in software to the servos' rates.
Diagnostics: ``u1`` is the whole unsaturated law, ``u2`` and ``S`` are zero, ``e2_dot`` is
the model prediction ``f2 + g2 u + M2_hat - x2c'``.

References
----------
Paper §4 and its ref. [18] (NDO backstepping flight control).
"""

from __future__ import annotations

import numba
import numpy as np

from autopilot.control.attitude_controller import filtered_inner_terms, finalize_step
from autopilot.control.disturbance_observer import ndo_kernel
from autopilot.control.inner_feedback import filter_feedback, filter_m2_hat
from autopilot.control.layout import (
    N_OUTPUT,
    N_STATE_BASELINE,
    FloatArray,
    gains_record,
    input_record,
    model_record,
    output_record,
    state_record,
)
from autopilot.control.linalg3 import invert3, matvec3
from autopilot.control.onboard_model import compute_model_terms
from autopilot.control.outer_loop import initial_common_state, outer_loop_kernel
from autopilot.control.reaching_law import rate_limit_command, saturate_command
from simlink.borrowed import borrowed


@numba.njit(cache=True)
def baseline_step_kernel(
    state: FloatArray,
    inp: FloatArray,
    dt_s: float,
    gains: FloatArray,
    model: FloatArray,
    coef: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Run one baseline step on flat vectors (the hot-loop entry point).

    Parameters
    ----------
    state : numpy.ndarray
        (N_STATE_BASELINE,) state, record ``ControlState`` (its TSMC fields unused) (not modified).
    inp : numpy.ndarray
        (N_INPUT,) input, record ``ControlInput``.
    dt_s : float
        Control step, s.
    gains : numpy.ndarray
        (N_GAINS,) ``BaselineGains.packed``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) Morelli coefficient matrix.

    Returns
    -------
    new_state, out : numpy.ndarray
        (N_STATE_BASELINE,) next state and (N_OUTPUT,) output, record ``ControlOutput``.
    """
    # The records are borrowed views (no reference counting): the arguments are held by
    # the caller and new_state and out are returned, so all outlive them.
    st, i = state_record(borrowed(state)), input_record(borrowed(inp))
    g = gains_record(borrowed(gains))
    f1, g1, f2, g2, _, _ = compute_model_terms(i, model_record(model), borrowed(coef))
    new_state = np.empty(N_STATE_BASELINE)
    out = np.zeros(N_OUTPUT)
    new, o = state_record(borrowed(new_state)), output_record(borrowed(out))
    outer_loop_kernel(st, i, dt_s, g, f1, g1, new, o)
    if filter_feedback(st, i, dt_s, g, new):
        f2, g2 = filtered_inner_terms(inp, new, model, coef)
    x2 = new.fb_x2
    known2 = f2 + matvec3(g2, i.surfaces.copy())
    z2_new, m2_raw, _ = ndo_kernel(st.z2, x2, known2, dt_s, g.l2)
    m2_hat = filter_m2_hat(st, m2_raw, dt_s, g, new)
    new.nu[:], new.e2_prev[:], new.e2_dot_filtered[:] = st.nu, st.e2_prev, st.e2_dot_filtered
    e2 = x2 - o.x2c
    g1t_e1 = matvec3(g1.T.copy(), o.e1 - new.xi)
    u = matvec3(invert3(g2), o.x2c_dot - g.k2 * e2 - f2 - m2_hat - g1t_e1)
    new.z2[:] = z2_new
    command = rate_limit_command(saturate_command(u, g.limits), st.cmd_prev, g.cmd_rate, dt_s)
    new.cmd_prev[:] = command
    o.command[:] = command
    o.e2[:], o.e2_dot[:] = e2, known2 + m2_hat - o.x2c_dot
    o.m2_hat[:], o.u1[:] = m2_hat, u
    return finalize_step(state, i, new_state, out, o), out


@numba.njit(cache=True)
def initial_state_kernel(
    inp: FloatArray, gains: FloatArray, model: FloatArray, coef: FloatArray
) -> FloatArray:
    """Return the bumpless engagement state vector.

    The same engagement rule as ``attitude_controller.initial_state_kernel``.

    Parameters
    ----------
    inp : numpy.ndarray
        (N_INPUT,) input at engagement, record ``ControlInput``.
    gains : numpy.ndarray
        (N_GAINS,) ``BaselineGains.packed``.
    model : numpy.ndarray
        (N_MODEL,) ``OnboardModelParams.packed``.
    coef : numpy.ndarray
        (19, 10) ``OnboardModelParams.morelli_coefficients``.

    Returns
    -------
    numpy.ndarray
        (N_STATE_BASELINE,) engagement state, record ``ControlState``.
    """
    i, g = input_record(inp), gains_record(gains)
    f1, g1, f2, g2, _, _ = compute_model_terms(i, model_record(model), coef)
    return initial_common_state(i, g, f1, g1, f2, g2, N_STATE_BASELINE)
