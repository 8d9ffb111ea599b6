"""A small 6-DOF test plant built on the onboard Morelli aerodynamics (test helper only).

The flight computer's own tests cannot use ``sitl_plant`` (the packages never import each
other), so closed-loop tests fly this plant: rigid body in body axes (flat Earth,
constant density), the onboard actuator model, and optionally the paper's uncertainties
(every coefficient scaled by 1 + 0.5 sin(0.5 pi t), moment disturbance
[0.5, 1.2, 1.5] 1e4 sin(t) N m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import fsolve

from autopilot.control import actuator_model
from autopilot.control.gains import OnboardModelParams
from autopilot.control.layout import pack_input
from autopilot.control.morelli import compute_coefficients

RHO_4000M_KG_M3 = 0.8194


@dataclass(frozen=True)
class Trim:
    alpha_rad: float
    elevator_rad: float
    thrust_n: float


def derivative(x, surf, thrust_n, m: OnboardModelParams, t_s, uncertain):
    u, v, w, phi, theta, _psi, p, q, r = x
    vt = math.sqrt(u * u + v * v + w * w)
    alpha, beta = math.atan2(w, u), math.asin(v / vt)
    qbar = 0.5 * RHO_4000M_KG_M3 * vt * vt
    rates_hat = np.array([p * m.span_m, q * m.chord_m, r * m.span_m]) / (2 * vt)
    c, _ = compute_coefficients(
        m.morelli_coefficients,
        np.array([alpha, beta]),
        surf,
        rates_hat,
        m.xcg_frac_mac,
        m.chord_m / m.span_m,
    )
    dist = np.zeros(3)
    if uncertain:
        c = c * (1.0 + 0.5 * math.sin(0.5 * math.pi * t_s))
        dist = np.array([0.5e4, 1.2e4, 1.5e4]) * math.sin(t_s)
    qs = qbar * m.wing_area_m2
    g = m.gravity_m_s2
    ax = (qs * c[0] + thrust_n) / m.mass_kg - g * math.sin(theta)
    ay = qs * c[1] / m.mass_kg + g * math.cos(theta) * math.sin(phi)
    az = qs * c[2] / m.mass_kg + g * math.cos(theta) * math.cos(phi)
    omega = np.array([p, q, r])
    jmat = np.array(
        [[m.ixx_kg_m2, 0, -m.ixz_kg_m2], [0, m.iyy_kg_m2, 0], [-m.ixz_kg_m2, 0, m.izz_kg_m2]]
    )
    moment = qs * np.array([m.span_m * c[3], m.chord_m * c[4], m.span_m * c[5]]) + dist
    hvec = jmat @ omega + np.array([m.engine_momentum_kg_m2_s, 0, 0])
    omega_dot = np.linalg.solve(jmat, moment - np.cross(omega, hvec))
    sphi, cphi, tth = math.sin(phi), math.cos(phi), math.tan(theta)
    return np.array(
        [
            r * v - q * w + ax,
            p * w - r * u + ay,
            q * u - p * v + az,
            p + tth * (q * sphi + r * cphi),
            q * cphi - r * sphi,
            (q * sphi + r * cphi) / math.cos(theta),
            *omega_dot,
        ]
    )


def trim_level(m: OnboardModelParams, vt_m_s: float) -> Trim:
    def residual(z):
        a, de, t = z
        x = np.array([vt_m_s * math.cos(a), 0, vt_m_s * math.sin(a), 0, a, 0, 0, 0, 0])
        d = derivative(x, np.array([de, 0, 0]), t * 1e4, m, 0.0, False)
        return [d[0], d[2], d[7]]

    a, de, t = fsolve(residual, [0.03, -0.02, 1.0], xtol=1e-12)
    return Trim(float(a), float(de), float(t * 1e4))


def observe(x, surf, target_rad, throttle) -> np.ndarray:
    """The controller's input vector (``layout.pack_input``) of the truth state ``x``."""
    u, v, w, phi, theta, psi, p, q, r = x
    vt = math.sqrt(u * u + v * v + w * w)
    return pack_input(
        (math.atan2(w, u), math.asin(v / vt), phi),
        theta,
        psi,
        (p, q, r),
        vt,
        0.5 * RHO_4000M_KG_M3 * vt * vt,
        throttle,
        target_rad,
        surf,
    )


def simulate(
    step_fn,
    state0,
    gains,
    m,
    act,
    trim: Trim,
    schedule,
    t_end_s,
    uncertain,
    dt_ctrl=0.004,
    substeps=4,
):
    """Fly ``step_fn`` (a controller kernel on flat arrays); return arrays of t, x1, cmd."""
    vt = 200.0
    x = np.array(
        [
            vt * math.cos(trim.alpha_rad),
            0,
            vt * math.sin(trim.alpha_rad),
            0,
            trim.alpha_rad,
            0,
            0,
            0,
            0,
        ]
    )
    surf = np.array([trim.elevator_rad, 0.0, 0.0])
    throttle = trim.thrust_n / m.thrust_per_throttle_n
    state = state0
    log_t, log_x1, log_cmd, log_y = [], [], [], []
    h = dt_ctrl / substeps
    n = int(round(t_end_s / dt_ctrl))
    for k in range(n):
        t = k * dt_ctrl
        inp = observe(x, surf, schedule(t), throttle)
        state, out = step_fn(state, inp, dt_ctrl, gains.packed, m.packed, m.morelli_coefficients)
        cmd = out[0:3].copy()
        for j in range(substeps):
            tj = t + j * h
            k1 = derivative(x, surf, trim.thrust_n, m, tj, uncertain)
            k2 = derivative(x + 0.5 * h * k1, surf, trim.thrust_n, m, tj + h / 2, uncertain)
            k3 = derivative(x + 0.5 * h * k2, surf, trim.thrust_n, m, tj + h / 2, uncertain)
            k4 = derivative(x + h * k3, surf, trim.thrust_n, m, tj + h, uncertain)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            surf = actuator_model.actuator_kernel(surf, cmd, h, act.packed)
        log_t.append(t + dt_ctrl)
        vtn = np.linalg.norm(x[0:3])
        log_x1.append([math.atan2(x[2], x[0]), math.asin(x[1] / vtn), x[3]])
        log_cmd.append(cmd)
        log_y.append(out[3:6].copy())
    return np.array(log_t), np.array(log_x1), np.array(log_cmd), np.array(log_y)
