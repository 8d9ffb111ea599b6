"""Boundary types of the attitude controllers and the flat-array layouts of their kernels.

Every controller step has the shape
``step(state, inp, dt_s, gains, model) -> (state, ControllerOutput)``. The arithmetic
runs in one numba kernel on flat float64 vectors; the ``*_IDX``/``*_SLICE`` constants
below are the only definition of those layouts, and the dataclasses here are the
named, typed view of them.

Axis orders used everywhere: ``x1 = [alpha, beta, phi]`` (rad),
``x2 = [p, q, r]`` (rad/s, body FRD), surfaces ``u = [elevator, aileron, rudder]``
(rad; positive elevator trailing edge down, positive aileron gives a negative roll
moment, positive rudder gives a negative yaw moment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from autopilot.errors import (
    FieldError,
    Interval,
    check_elements,
    check_range,
)

FloatArray = npt.NDArray[np.float64]

# ---------------------------------------------------------------- input vector layout
IN_ALPHA, IN_BETA, IN_PHI, IN_THETA, IN_PSI = 0, 1, 2, 3, 4
IN_P, IN_Q, IN_R = 5, 6, 7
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
ST_NU = slice(18, 21)  #: reaching-law integral nu (u2 = -g2^-1 nu), rad/s^2
ST_E2_PREV = slice(21, 24)  #: previous e2 for the measured e2-dot, rad/s
ST_E2DOT_FILT = slice(24, 27)  #: low-passed measured e2-dot, rad/s^2
N_STATE_TSMC = 27
N_STATE_BASELINE = 18  #: the baseline uses ST_YC .. ST_Z2 only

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
N_GAINS = 30
E2DOT_MODEL, E2DOT_MEASURED = 0, 1

# ---------------------------------------------------------------- model vector layout
MD_MASS, MD_XCG, MD_IXX, MD_IYY, MD_IZZ, MD_IXZ, MD_HENG = 0, 1, 2, 3, 4, 5, 6
MD_S, MD_B, MD_CBAR, MD_G, MD_THRUST_PER_THROTTLE = 7, 8, 9, 10, 11
N_MODEL = 12

# ---------------------------------------------------------------- output vector layout
OUT_CMD = slice(0, 3)  #: elevator, aileron, rudder commands, rad (saturated)
OUT_YC, OUT_YC_DOT = slice(3, 6), slice(6, 9)
OUT_E1, OUT_E2, OUT_E2DOT, OUT_S = slice(9, 12), slice(12, 15), slice(15, 18), slice(18, 21)
OUT_M1, OUT_M2 = slice(21, 24), slice(24, 27)
OUT_U1, OUT_U2 = slice(27, 30), slice(30, 33)
OUT_X2C_BAR, OUT_X2C, OUT_X2C_DOT = slice(33, 36), slice(36, 39), slice(39, 42)
OUT_VALID = 42  #: 1.0 if every computed quantity was finite, else 0.0 (command held)
N_OUTPUT = 43


X1_AXES = ("alpha", "beta", "phi")  #: element names of a gain on x1 (k1)
X2_AXES = ("p", "q", "r")  #: element names of a gain on x2 (k2, k3, a)
SURFACE_AXES = ("elevator", "aileron", "rudder")  #: element names of a per-surface value
_POSITIVE = Interval(0.0)
_OVER_ONE = Interval(1.0)


def _vec3(values: object, name: str) -> FloatArray:
    try:
        arr = np.array(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise FieldError(name, values, "must be 3 numbers") from None
    if arr.shape != (3,):
        raise FieldError(name, arr.shape, "must have 3 elements", got=f"shape {arr.shape}")
    arr.setflags(write=False)
    return arr


MASS_RANGE_KG = Interval(5000.0, 20000.0, high_closed=False, unit="kg")
XCG_RANGE_FRAC_MAC = Interval(0.2, 0.45, high_closed=False)


def check_loading(mass_kg: float, xcg_frac_mac: float) -> None:
    """Raise ``FieldError`` unless a loading's mass and c.g. are in the model's range."""
    check_range("mass_kg", mass_kg, MASS_RANGE_KG)
    check_range("xcg_frac_mac", xcg_frac_mac, XCG_RANGE_FRAC_MAC)


@dataclass(frozen=True, slots=True)
class OnboardModelParams:
    """Mass properties, geometry and engine estimate of the onboard F-16 model."""

    mass_kg: float  #: aircraft mass, kg, (5000, 20000)
    xcg_frac_mac: float  #: c.g. position, fraction of mean chord, (0.2, 0.45)
    ixx_kg_m2: float  #: roll inertia, kg m^2, > 0
    iyy_kg_m2: float  #: pitch inertia, kg m^2, > 0
    izz_kg_m2: float  #: yaw inertia, kg m^2, > 0
    ixz_kg_m2: float  #: product of inertia (J has -Ixz off-diagonal), kg m^2, Ixz^2 < Ixx Izz
    engine_momentum_kg_m2_s: float  #: engine angular momentum along +x body, kg m^2/s
    wing_area_m2: float  #: reference area S, m^2
    span_m: float  #: wing span b, m
    chord_m: float  #: mean aerodynamic chord c-bar, m
    gravity_m_s2: float  #: gravitational acceleration, m/s^2
    thrust_per_throttle_n: float  #: onboard thrust estimate T = k * throttle, N
    morelli_coefficients: FloatArray  #: (19, 10) Morelli 1998 coefficients, see data
    packed: FloatArray = field(init=False, repr=False, compare=False)  #: (N_MODEL,)

    def __post_init__(self) -> None:
        check_loading(self.mass_kg, self.xcg_frac_mac)
        for name in ("ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2"):
            check_range(name, getattr(self, name), Interval(0.0, unit="kg m^2"))
        if not self.ixz_kg_m2**2 < self.ixx_kg_m2 * self.izz_kg_m2:
            bound = math.floor(10.0 * math.sqrt(max(self.ixx_kg_m2 * self.izz_kg_m2, 0.0)))
            raise FieldError(
                "ixz_kg_m2",
                self.ixz_kg_m2,
                f"must satisfy ixz^2 < ixx izz, here |ixz| < {bound / 10:g} kg m^2",
                note="a positive-definite inertia matrix",
            )
        if np.shape(self.morelli_coefficients) != (19, 10):
            raise FieldError(
                "morelli_coefficients",
                None,
                "must have shape (19, 10)",
                got=f"shape {np.shape(self.morelli_coefficients)}",
            )
        packed = np.array(
            [
                self.mass_kg,
                self.xcg_frac_mac,
                self.ixx_kg_m2,
                self.iyy_kg_m2,
                self.izz_kg_m2,
                self.ixz_kg_m2,
                self.engine_momentum_kg_m2_s,
                self.wing_area_m2,
                self.span_m,
                self.chord_m,
                self.gravity_m_s2,
                self.thrust_per_throttle_n,
            ],
            dtype=np.float64,
        )
        packed.setflags(write=False)
        object.__setattr__(self, "packed", packed)
        object.__setattr__(
            self,
            "morelli_coefficients",
            np.ascontiguousarray(self.morelli_coefficients, dtype=np.float64),
        )


@dataclass(frozen=True, slots=True)
class CommandFilterGains:
    """Second-order command filter ``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` per axis."""

    natural_frequency_rad_s: float  #: wn, rad/s, (0, 50]
    damping_ratio: float  #: zeta, dimensionless, (0, 1) (underdamped form)

    def __post_init__(self) -> None:
        check_range(
            "natural_frequency_rad_s",
            self.natural_frequency_rad_s,
            Interval(0.0, 50.0, unit="rad/s"),
        )
        check_range(
            "damping_ratio",
            self.damping_ratio,
            Interval(0.0, 1.0, high_closed=False),
            note="the underdamped form",
        )


@dataclass(frozen=True, slots=True)
class NtdGains:
    """Nonlinear tracking differentiator, eq. (2)-(3)."""

    gamma: float  #: acceleration bound gamma, (unit of signal)/s^2, (0, 1e4]
    delta: float  #: boundary layer of sat(), unit of signal, (0, 1]
    substeps: int  #: integration sub-steps per control step, [1, 64]
    damping_ratio: float = 0.0  #: boundary-layer damping zeta, [0, 2] (0: the paper's law)

    def __post_init__(self) -> None:
        check_range("gamma", self.gamma, Interval(0.0, 1e4))
        check_range("delta", self.delta, Interval(0.0, 1.0))
        check_range("substeps", self.substeps, Interval(1.0, 64.0, low_closed=True))
        check_range("damping_ratio", self.damping_ratio, Interval(0.0, 2.0, low_closed=True))


@dataclass(frozen=True, slots=True)
class NdoGains:
    """Gain scales of the observers: L1 = c1 diag(1 + x1^2), L2 = c2 diag(1 + x2^2)."""

    outer_gain_1_s: float  #: c1 of L1, 1/s, > 0.25 (paper: L1 > I/4)
    inner_gain_1_s: float  #: c2 of L2, 1/s, > 0

    def __post_init__(self) -> None:
        check_range(
            "outer_gain_1_s",
            self.outer_gain_1_s,
            Interval(0.25, unit="1/s"),
            note="paper: L1 > I/4",
        )
        check_range("inner_gain_1_s", self.inner_gain_1_s, Interval(0.0, unit="1/s"))


SURFACE_LIMIT_RANGE_RAD = Interval(0.0, 0.6, unit="rad")


@dataclass(frozen=True, slots=True)
class SurfaceLimits:
    """Surface position limits used to saturate the command (and the actuator model)."""

    elevator_rad: float  #: rad, (0, 0.6]
    aileron_rad: float  #: rad, (0, 0.6]
    rudder_rad: float  #: rad, (0, 0.6]

    def __post_init__(self) -> None:
        for name in ("elevator_rad", "aileron_rad", "rudder_rad"):
            check_range(name, getattr(self, name), SURFACE_LIMIT_RANGE_RAD)

    def as_array(self) -> FloatArray:
        """Return the limits as ``[elevator, aileron, rudder]``, rad, shape (3,)."""
        return np.array([self.elevator_rad, self.aileron_rad, self.rudder_rad])


def _pack_common(
    k1: FloatArray,
    k2: FloatArray,
    cf: CommandFilterGains,
    ntd: NtdGains,
    ndo: NdoGains,
    limits: SurfaceLimits,
) -> FloatArray:
    packed = np.zeros(N_GAINS)
    packed[GN_K1], packed[GN_K2] = k1, k2
    packed[GN_NTD_GAMMA], packed[GN_NTD_DELTA] = ntd.gamma, ntd.delta
    packed[GN_NTD_SUBSTEPS] = ntd.substeps
    packed[GN_NTD_DAMPING] = ntd.damping_ratio
    packed[GN_L1], packed[GN_L2] = ndo.outer_gain_1_s, ndo.inner_gain_1_s
    packed[GN_CF_WN], packed[GN_CF_ZETA] = cf.natural_frequency_rad_s, cf.damping_ratio
    packed[GN_LIMIT] = limits.as_array()
    return packed


@dataclass(frozen=True, slots=True)
class TsmcGains:
    """Gains of the filtering-backstepping terminal sliding mode controller."""

    k1: FloatArray  #: (3,) outer-loop gain of eq. (8), 1/s, > 1 (paper: k1 > I)
    k2: FloatArray  #: (3,) linear reaching gain of eq. (14), 1/s^2, > 0
    k3: FloatArray  #: (3,) switching gain of eq. (14), rad/s^3, > 0
    surface_coefficient: FloatArray  #: (3,) a of eq. (11), s^(rho1/rho2), > 0
    rho1: int  #: odd, 1 < rho1/rho2 < 2
    rho2: int  #: odd
    e2dot_source: str  #: "model" (f2 + g2 u + M2hat - dx2c) or "measured"
    e2dot_filter_tau_s: float  #: low-pass time constant of the measured e2-dot, s, > 0
    command_filter: CommandFilterGains
    ntd: NtdGains
    ndo: NdoGains
    limits: SurfaceLimits
    #: anti-windup margin on the servo's rate-saturation gap, >= 1 (inf: position limits only)
    rate_anti_windup_margin: float = math.inf
    #: (3,) gap |command - deflection| at which the modelled servo rate-limits, rad
    #: (rate_limit / bandwidth, from the onboard actuator model; inf: no rate limit)
    servo_rate_gap_rad: FloatArray = field(default_factory=lambda: np.full(3, math.inf))
    packed: FloatArray = field(init=False, repr=False, compare=False)  #: (N_GAINS,)

    def __post_init__(self) -> None:
        for name, allowed, axes, note in (
            ("k1", _OVER_ONE, X1_AXES, "stability condition k1 > I"),
            ("k2", _POSITIVE, X2_AXES, ""),
            ("k3", _POSITIVE, X2_AXES, ""),
            ("surface_coefficient", _POSITIVE, X2_AXES, ""),
        ):
            arr = _vec3(getattr(self, name), name)
            check_elements(name, arr, allowed, axes, note)
            object.__setattr__(self, name, arr)
        for name in ("rho1", "rho2"):
            value = getattr(self, name)
            if not (value > 0 and value % 2 == 1):
                raise FieldError(name, value, "must be a positive odd integer")
        if not 1 < self.rho1 / self.rho2 < 2:
            raise FieldError(
                "rho1",
                self.rho1,
                f"must be in ({self.rho2}, {2 * self.rho2}) with rho2 = {self.rho2}",
                note="1 < rho1/rho2 < 2",
            )
        if self.e2dot_source not in ("model", "measured"):
            raise FieldError("e2dot_source", self.e2dot_source, "must be 'model' or 'measured'")
        check_range("e2dot_filter_tau_s", self.e2dot_filter_tau_s, Interval(0.0, unit="s"))
        check_range(
            "rate_anti_windup_margin",
            self.rate_anti_windup_margin,
            Interval(1.0, low_closed=True, inf_ok=True),
            note="inf: position limits only",
        )
        gap = _vec3(self.servo_rate_gap_rad, "servo_rate_gap_rad")
        check_elements(
            "servo_rate_gap_rad",
            gap,
            Interval(0.0, unit="rad", inf_ok=True),
            SURFACE_AXES,
            note="inf: no rate limit",
        )
        object.__setattr__(self, "servo_rate_gap_rad", gap)
        packed = _pack_common(
            self.k1, self.k2, self.command_filter, self.ntd, self.ndo, self.limits
        )
        packed[GN_K3], packed[GN_A] = self.k3, self.surface_coefficient
        packed[GN_RHO1], packed[GN_RHO2] = self.rho1, self.rho2
        packed[GN_E2DOT_SOURCE] = E2DOT_MODEL if self.e2dot_source == "model" else E2DOT_MEASURED
        packed[GN_E2DOT_TAU] = self.e2dot_filter_tau_s
        packed[GN_RATE_GAP] = self.rate_anti_windup_margin * gap
        packed.setflags(write=False)
        object.__setattr__(self, "packed", packed)


@dataclass(frozen=True, slots=True)
class BaselineGains:
    """Gains of the NDO backstepping baseline (the paper's ref. [18])."""

    k1: FloatArray  #: (3,) outer-loop gain, 1/s, > 1 (stability condition k1 > I)
    k2: FloatArray  #: (3,) inner-loop gain, 1/s, > 0
    command_filter: CommandFilterGains
    ntd: NtdGains
    ndo: NdoGains
    limits: SurfaceLimits
    packed: FloatArray = field(init=False, repr=False, compare=False)  #: (N_GAINS,)

    def __post_init__(self) -> None:
        for name, allowed, axes, note in (
            ("k1", _OVER_ONE, X1_AXES, "stability condition k1 > I"),
            ("k2", _POSITIVE, X2_AXES, ""),
        ):
            arr = _vec3(getattr(self, name), name)
            check_elements(name, arr, allowed, axes, note)
            object.__setattr__(self, name, arr)
        packed = _pack_common(
            self.k1, self.k2, self.command_filter, self.ntd, self.ndo, self.limits
        )
        packed.setflags(write=False)
        object.__setattr__(self, "packed", packed)


@dataclass(frozen=True, slots=True)
class ControllerInput:
    """What one control step reads: the estimate, the target and the actual surfaces."""

    alpha_rad: float  #: angle of attack, rad
    beta_rad: float  #: sideslip, rad
    phi_rad: float  #: roll angle, rad
    theta_rad: float  #: pitch angle, rad
    psi_rad: float  #: heading, rad
    p_rad_s: float  #: body roll rate, rad/s
    q_rad_s: float  #: body pitch rate, rad/s
    r_rad_s: float  #: body yaw rate, rad/s
    airspeed_m_s: float  #: true airspeed, m/s, > 0
    dynamic_pressure_pa: float  #: q-bar, Pa
    throttle_frac: float  #: throttle, 0..1
    alpha_target_rad: float  #: target alpha y_d, rad
    beta_target_rad: float  #: target beta y_d, rad
    phi_target_rad: float  #: target roll y_d, rad
    elevator_rad: float  #: modelled/measured ACTUAL elevator deflection, rad
    aileron_rad: float  #: modelled/measured ACTUAL aileron deflection, rad
    rudder_rad: float  #: modelled/measured ACTUAL rudder deflection, rad

    def to_array(self) -> FloatArray:
        """Return the flat input vector, shape (N_INPUT,), layout ``IN_*``."""
        return np.array([getattr(self, name) for name in self.__slots__], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class ControllerDiagnostics:
    """Internal signals of one step (all (3,) arrays, axis order in the module doc)."""

    y_c_rad: FloatArray  #: filtered command y_c, rad
    y_c_dot_rad_s: FloatArray  #: its rate, rad/s
    e1_rad: FloatArray  #: outer tracking error x1 - y_c, rad
    e2_rad_s: FloatArray  #: inner tracking error x2 - x2c, rad/s
    e2_dot_rad_s2: FloatArray  #: e2-dot used by eq. (11)/(14), rad/s^2
    sliding_surface: FloatArray  #: S of eq. (11), rad/s (zero for the baseline)
    m1_hat_rad_s: FloatArray  #: outer disturbance estimate, rad/s
    m2_hat_rad_s2: FloatArray  #: inner disturbance estimate, rad/s^2
    u1_rad: FloatArray  #: equivalent part of the surface command, rad
    u2_rad: FloatArray  #: reaching-law part of the surface command, rad
    x2c_bar_rad_s: FloatArray  #: virtual control of eq. (8), rad/s
    x2c_rad_s: FloatArray  #: NTD-filtered virtual control, rad/s
    x2c_dot_rad_s2: FloatArray  #: its NTD derivative, rad/s^2
    valid: bool  #: False if a non-finite value appeared; the command then holds


@dataclass(frozen=True, slots=True)
class ControllerOutput:
    """Surface command of one step (saturated at the limits) and its diagnostics."""

    elevator_cmd_rad: float  #: rad, positive trailing edge down
    aileron_cmd_rad: float  #: rad
    rudder_cmd_rad: float  #: rad
    diagnostics: ControllerDiagnostics

    @staticmethod
    def from_array(out: FloatArray) -> ControllerOutput:
        """Build the output from a flat kernel output vector (layout ``OUT_*``)."""
        diag = ControllerDiagnostics(
            out[OUT_YC].copy(),
            out[OUT_YC_DOT].copy(),
            out[OUT_E1].copy(),
            out[OUT_E2].copy(),
            out[OUT_E2DOT].copy(),
            out[OUT_S].copy(),
            out[OUT_M1].copy(),
            out[OUT_M2].copy(),
            out[OUT_U1].copy(),
            out[OUT_U2].copy(),
            out[OUT_X2C_BAR].copy(),
            out[OUT_X2C].copy(),
            out[OUT_X2C_DOT].copy(),
            bool(out[OUT_VALID] > 0.5),
        )
        return ControllerOutput(float(out[0]), float(out[1]), float(out[2]), diag)


@dataclass(frozen=True, slots=True)
class TsmcState:
    """Memory of the TSMC between steps (all (3,) arrays, axis order in the module doc)."""

    y_c_rad: FloatArray  #: command-filter output, rad
    y_c_dot_rad_s: FloatArray  #: command-filter rate, rad/s
    x2c_rad_s: FloatArray  #: NTD tracking signal (filtered virtual control), rad/s
    x2c_dot_rad_s2: FloatArray  #: NTD derivative signal, rad/s^2
    z1_rad_s: FloatArray  #: outer NDO internal state, rad/s
    z2_rad_s2: FloatArray  #: inner NDO internal state, rad/s^2
    nu_rad_s2: FloatArray  #: reaching-law integral, u2 = -g2^-1 nu, rad/s^2
    e2_prev_rad_s: FloatArray  #: previous e2 (measured e2-dot source), rad/s
    e2_dot_filtered_rad_s2: FloatArray  #: low-passed measured e2-dot, rad/s^2

    def to_array(self) -> FloatArray:
        """Return the flat state vector, shape (N_STATE_TSMC,), layout ``ST_*``."""
        return np.concatenate([getattr(self, name) for name in self.__slots__])

    @staticmethod
    def from_array(state: FloatArray) -> TsmcState:
        """Build the state from a flat vector of layout ``ST_*``."""
        return TsmcState(*(state[3 * i : 3 * i + 3].copy() for i in range(9)))


@dataclass(frozen=True, slots=True)
class BaselineState:
    """Memory of the backstepping baseline between steps (all (3,) arrays)."""

    y_c_rad: FloatArray  #: command-filter output, rad
    y_c_dot_rad_s: FloatArray  #: command-filter rate, rad/s
    x2c_rad_s: FloatArray  #: NTD tracking signal, rad/s
    x2c_dot_rad_s2: FloatArray  #: NTD derivative signal, rad/s^2
    z1_rad_s: FloatArray  #: outer NDO internal state, rad/s
    z2_rad_s2: FloatArray  #: inner NDO internal state, rad/s^2

    def to_array(self) -> FloatArray:
        """Return the flat state vector, shape (N_STATE_BASELINE,), layout ``ST_*``."""
        return np.concatenate([getattr(self, name) for name in self.__slots__])

    @staticmethod
    def from_array(state: FloatArray) -> BaselineState:
        """Build the state from a flat vector of layout ``ST_*`` (first 18 entries)."""
        return BaselineState(*(state[3 * i : 3 * i + 3].copy() for i in range(6)))
