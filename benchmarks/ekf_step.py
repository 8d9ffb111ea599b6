"""Cost of one EKF step per IMU frame: ours beside a plain filterpy EKF doing the same work.

A coordinated turn at 200 m/s (45 deg bank, alpha 5 deg, wind) is sampled as the flight
computer sees it: IMU at 250 Hz, magnetometer, baro, pitot and vanes at 50 Hz, GPS at
10 Hz arriving 0.1 s late. Two filters run the same frames:

* ours: ``autopilot.estimation.ekf.step`` (compiled kernels, one call per frame);
* filterpy: ``filterpy.kalman.ExtendedKalmanFilter`` with 22 error states, pure-numpy
  model functions (the same strapdown, Jacobians, chi-square gates and delayed-GPS
  history), ``ekf.predict()`` and one ``ekf.update(z, HJacobian, Hx, R)`` per sample.

Each step is timed alone (``perf_counter_ns`` around the call). The rounds interleave
the two filters so that noise from a shared machine falls on both; each round replays
the sequence from the same start after a warm-up. Also timed: filterpy's functional
``predict``/``update`` on 22 states, which decided what runs inside our step (see
``autopilot/estimation/ekf.py``).

Run from the repository root::

    python benchmarks/ekf_step.py                  # 5 rounds of 20 simulated s
    python benchmarks/ekf_step.py --seconds 5 --rounds 3 --json ekf.json
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT))

from filterpy.kalman import ExtendedKalmanFilter  # noqa: E402
from filterpy.kalman import predict as fp_predict  # noqa: E402
from filterpy.kalman import update as fp_update  # noqa: E402

from autopilot.config import load_autopilot_config  # noqa: E402
from autopilot.estimation.ekf import step  # noqa: E402
from autopilot.estimation.initialisation import state_from_known  # noqa: E402
from autopilot.estimation.types import EkfParams, KnownState  # noqa: E402
from autopilot.messages import (  # noqa: E402
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    VaneSample,
)

G = 9.80665
IMU_PERIOD_US = 4000
GOAL_MEDIAN_US = 50.0
WARMUP_FRAMES = 500
FIELD_NED = np.array([0.21, 0.0, 0.43])
N_ERR = 22


# --------------------------------------------------------------------------- frames
def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _euler_to_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    return _rot_z(psi) @ ry @ rx


def _matrix_to_quat(r: np.ndarray) -> np.ndarray:
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    return np.array(
        [
            w,
            (r[2, 1] - r[1, 2]) / (4 * w),
            (r[0, 2] - r[2, 0]) / (4 * w),
            (r[1, 0] - r[0, 1]) / (4 * w),
        ]
    )


def _isa(h: float) -> tuple[float, float]:
    t = 288.15 - 0.0065 * h
    return 101325.0 * (t / 288.15) ** (G / (287.05287 * 0.0065)), t


@dataclass(frozen=True)
class Flight:
    frames: list[SensorFrame]
    known: KnownState


def coordinated_turn(seconds: float, seed: int) -> Flight:
    """Frames of a steady coordinated turn with sensor noise (the benchmark's input)."""
    rng = np.random.default_rng(seed)
    v, alpha, bank, wind = 200.0, math.radians(5.0), math.radians(45.0), np.array([8.0, -5, 0])
    rate = G * math.tan(bank) / v
    r0 = _euler_to_matrix(bank, alpha * math.cos(bank), 0.3)
    v_r_b = v * np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    omega_b = r0.T @ np.array([0.0, 0.0, rate])
    force_b = r0.T @ (np.cross([0.0, 0.0, rate], r0 @ v_r_b) - [0.0, 0.0, G])
    n = round(seconds * 1e6 / IMU_PERIOD_US) + 1
    pos = np.zeros((n, 3))
    pos[0] = [0.0, 0.0, -4000.0]
    vel = np.array([_rot_z(rate * k * IMU_PERIOD_US * 1e-6) @ r0 @ v_r_b + wind for k in range(n)])
    pos[1:] = pos[0] + np.cumsum(0.5 * (vel[1:] + vel[:-1]) * IMU_PERIOD_US * 1e-6, axis=0)
    frames = []
    for k in range(n):
        t_us, r = k * IMU_PERIOD_US, _rot_z(rate * k * IMU_PERIOD_US * 1e-6) @ r0
        imu = ImuSample(
            t_us,
            force_b + 0.01 * rng.standard_normal(3),
            omega_b + math.radians(0.03) * rng.standard_normal(3),
        )
        extra: dict = {}
        if k % 5 == 0:
            p_s, t_k = _isa(-pos[k, 2])
            mach = v / math.sqrt(1.4 * 287.05287 * t_k)
            extra = dict(
                mag=MagSample(t_us, r.T @ FIELD_NED + 0.002 * rng.standard_normal(3)),
                baro=BaroSample(t_us, p_s + 2.0 * rng.standard_normal(), t_k),
                pitot=PitotSample(
                    t_us, p_s * ((1 + 0.2 * mach**2) ** 3.5 - 1) + 5.0 * rng.standard_normal()
                ),
                vanes=VaneSample(
                    t_us,
                    alpha + math.radians(0.1) * rng.standard_normal(),
                    math.radians(0.1) * rng.standard_normal(),
                ),
            )
        if k % 25 == 0 and k >= 25:
            j = k - 25
            extra["gps"] = GpsSample(
                j * IMU_PERIOD_US,
                pos[j] + [0.5, 0.5, 1.0] * rng.standard_normal(3),
                vel[j] + [0.05, 0.05, 0.1] * rng.standard_normal(3),
            )
        frames.append(SensorFrame(t_us, imu, **extra))
    known = KnownState(0, _matrix_to_quat(r0), vel[0], pos[0], wind, math.radians(0.5), 1.0, 1.0)
    return Flight(frames, known)


# --------------------------------------------------------------------------- filterpy EKF
def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _qexp(rv: np.ndarray) -> np.ndarray:
    a = float(np.linalg.norm(rv))
    if a < 1e-9:
        return np.concatenate([[1.0], 0.5 * rv])
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) / a * rv])


def _qrot(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


class FilterpyEkf:
    """The same error-state EKF on filterpy's ExtendedKalmanFilter, models in numpy."""

    def __init__(self, known: KnownState, imu: ImuSample, params: EkfParams) -> None:
        self.p = params
        self.q, self.v = np.array(known.attitude_q, float), np.array(known.velocity_ned_m_s)
        self.pos, self.w = np.array(known.position_ned_m), np.array(known.wind_ned_m_s)
        self.bg, self.ba, self.bh, self.bm = np.zeros(3), np.zeros(3), 0.0, np.zeros(3)
        self.ekf = ExtendedKalmanFilter(dim_x=N_ERR, dim_z=6)
        sig = (
            [known.attitude_sigma_rad] * 3
            + [known.velocity_sigma_m_s] * 3
            + [known.position_sigma_m] * 3
            + [params.initial_gyro_bias_sigma_rad_s] * 3
            + [params.initial_accel_bias_sigma_m_s2] * 3
            + [params.initial_wind_sigma_m_s] * 3
            + [params.initial_baro_bias_sigma_m]
            + [params.initial_mag_bias_sigma_gauss] * 3
        )
        self.ekf.P = np.diag(np.square(sig))
        self.last = np.concatenate([imu.omega_b_rad_s, imu.specific_force_b_m_s2])
        self.t_us = known.time_us
        self.hist: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.air = (np.nan, np.nan)

    def _predict(self, t_us: int, imu: np.ndarray, dt: float) -> None:
        mean = 0.5 * (self.last + imu)
        om, f = mean[:3] - self.bg, mean[3:] - self.ba
        r_mid = _qrot(_qmul(self.q, _qexp(0.5 * om * dt)))
        dv = (r_mid @ f + [0.0, 0.0, self.p.gravity_m_s2]) * dt
        dp = self.v * dt + 0.5 * dv * dt
        self.q = _qmul(self.q, _qexp(om * dt))
        self.q /= np.linalg.norm(self.q)
        self.v, self.pos = self.v + dv, self.pos + dp
        F = np.eye(N_ERR)
        F[0:3, 0:3], F[0:3, 9:12] = _qrot(_qexp(om * dt)).T, -dt * np.eye(3)
        F[3:6, 0:3], F[3:6, 12:15] = -r_mid @ _skew(f) * dt, -r_mid * dt
        F[6:9, 3:6] = dt * np.eye(3)
        p = self.p
        q = (
            np.array(
                [p.gyro_noise_density_rad_s_rt_hz] * 3
                + [p.accel_noise_density_m_s2_rt_hz] * 3
                + [0.0] * 3
                + [p.gyro_bias_walk_rad_s_rt_s] * 3
                + [p.accel_bias_walk_m_s2_rt_s] * 3
                + [p.wind_walk_horizontal_m_s_rt_s] * 2
                + [p.wind_walk_vertical_m_s_rt_s]
                + [p.baro_bias_walk_m_rt_s]
                + [p.mag_bias_walk_gauss_rt_s] * 3
            )
            ** 2
            * dt
        )
        self.ekf.F, self.ekf.Q = F, np.diag(q)
        self.ekf.x = np.zeros(N_ERR)
        self.ekf.predict()
        self.hist = [(t, a + dp, b + dv) for t, a, b in self.hist[-self.p.history_length + 1 :]]
        self.hist.append((float(t_us), np.zeros(3), np.zeros(3)))

    def _fuse(self, z: np.ndarray, h: np.ndarray, H: np.ndarray, r_diag: np.ndarray) -> None:
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(h))):
            return
        R = np.diag(r_diag)
        y = z - h
        S = H @ self.ekf.P @ H.T + R
        if float(y @ np.linalg.solve(S, y)) > self.p.gates_nis[z.size]:
            return
        self.ekf.x = np.zeros(N_ERR)
        self.ekf.update(z, lambda _x: H, lambda _x: h, R=R)
        dx = self.ekf.x
        self.q = _qmul(self.q, _qexp(dx[0:3]))
        self.q /= np.linalg.norm(self.q)
        self.v, self.pos = self.v + dx[3:6], self.pos + dx[6:9]
        self.bg, self.ba, self.w = self.bg + dx[9:12], self.ba + dx[12:15], self.w + dx[15:18]
        self.bh += dx[18]
        self.bm = self.bm + dx[19:22]

    def _air_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        r = _qrot(self.q)
        v_r = r.T @ (self.v - self.w)
        J = np.zeros((3, N_ERR))
        J[:, 0:3], J[:, 3:6], J[:, 15:18] = _skew(v_r), r.T, -r.T
        return v_r, J

    def _gps(self, fr: SensorFrame) -> None:
        assert fr.gps is not None
        t_fix = float(fr.gps.time_us)
        rows = [row for row in self.hist if row[0] <= t_fix]
        if not rows:
            return
        _, dp, dv = rows[-1]
        H = np.zeros((6, N_ERR))
        H[0:3, 6:9], H[3:6, 3:6] = np.eye(3), np.eye(3)
        p = self.p
        r = (
            np.array(
                [p.gps_position_horizontal_sigma_m] * 2
                + [p.gps_position_vertical_sigma_m]
                + [p.gps_velocity_horizontal_sigma_m_s] * 2
                + [p.gps_velocity_vertical_sigma_m_s]
            )
            ** 2
        )
        z = np.concatenate([fr.gps.position_ned_m, fr.gps.velocity_ned_m_s])
        self._fuse(z, np.concatenate([self.pos - dp, self.v - dv]), H, r)

    def _air_data(self, fr: SensorFrame) -> None:
        p = self.p
        if fr.baro is not None:
            ps = fr.baro.static_pressure_pa
            self.air = (ps, fr.baro.temperature_k)
            ratio = (ps / 101325.0) ** 0.190263
            H = np.zeros((1, N_ERR))
            H[0, 8], H[0, 18] = -1.0, 1.0
            dh_dp = -288.15 * 287.05287 * ratio / (G * ps)
            self._fuse(
                np.array([288.15 / 0.0065 * (1 - ratio)]),
                np.array([-self.pos[2] + self.bh]),
                H,
                np.array([(2.0 * dh_dp) ** 2]),
            )
        if fr.mag is not None:
            h = _qrot(self.q).T @ p.earth_field_ned_gauss
            H = np.zeros((3, N_ERR))
            H[:, 0:3], H[:, 19:22] = _skew(h), np.eye(3)
            self._fuse(
                np.asarray(fr.mag.field_b_gauss), h + self.bm, H, np.full(3, p.mag_sigma_gauss**2)
            )
        if fr.pitot is not None:
            rel = self.v - self.w
            speed = float(np.linalg.norm(rel))
            ps, tk = self.air
            a = math.sqrt(1.4 * 287.05287 * tk)
            m = speed / a
            H = np.zeros((1, N_ERR))
            dq_dv = 1.4 * ps * m * (1 + 0.2 * m * m) ** 2.5 / a
            H[0, 3:6], H[0, 15:18] = dq_dv * rel / speed, -dq_dv * rel / speed
            q_c = ps * ((1 + 0.2 * m * m) ** 3.5 - 1)
            r = (
                p.pitot_sigma_pa**2
                + (q_c / ps * p.baro_pressure_sigma_pa) ** 2
                + (dq_dv * speed / (2 * tk) * p.baro_temperature_sigma_k) ** 2
            )
            self._fuse(
                np.array([fr.pitot.differential_pressure_pa]), np.array([q_c]), H, np.array([r])
            )
        if fr.vanes is not None:
            self._vanes(fr)

    def _vanes(self, fr: SensorFrame) -> None:
        assert fr.vanes is not None
        p = self.p
        v_r, J = self._air_velocity()
        u, v, w = v_r
        s2, V2 = u * u + w * w, float(v_r @ v_r)
        s = math.sqrt(s2)
        d = np.array([[-w / s2, 0, u / s2], [-u * v / (s * V2), s / V2, -v * w / (s * V2)]])
        om, f = self.last[:3] - self.bg, self.last[3:] - self.ba
        v_r_dot = -np.cross(om, v_r) + f + _qrot(self.q)[2] * p.gravity_m_s2
        speed_dot = float(v_r @ v_r_dot) / math.sqrt(V2)
        rates = np.array(
            [
                (u * v_r_dot[2] - w * v_r_dot[0]) / s2,
                (v_r_dot[1] - v * speed_dot / math.sqrt(V2)) / s,
            ]
        )
        h = np.array([math.atan2(w, u), math.asin(v / math.sqrt(V2))])
        self._fuse(
            np.array([fr.vanes.alpha_rad, fr.vanes.beta_rad]),
            h - p.vane_time_constant_s * rates,
            d @ J,
            np.full(2, p.vane_sigma_rad**2),
        )

    def step(self, fr: SensorFrame) -> None:
        imu = np.concatenate([fr.imu.omega_b_rad_s, fr.imu.specific_force_b_m_s2])
        self._predict(fr.imu.time_us, imu, (fr.imu.time_us - self.t_us) * 1e-6)
        self.last, self.t_us = imu, fr.imu.time_us
        if fr.gps is not None:
            self._gps(fr)
        self._air_data(fr)


# --------------------------------------------------------------------------- timing
def time_ours(flight: Flight, params: EkfParams) -> tuple[np.ndarray, np.ndarray]:
    frames = flight.frames
    state = state_from_known(flight.known, params, frames[0].imu)
    for frame in frames[1:WARMUP_FRAMES]:
        state, _, _ = step(state, frame, params)
    state = state_from_known(flight.known, params, frames[0].imu)
    out = np.empty(len(frames) - 1)
    clock = time.perf_counter_ns
    gc.collect()
    gc.disable()
    try:
        for i, frame in enumerate(frames[1:]):
            t0 = clock()
            state, _, _ = step(state, frame, params)
            out[i] = clock() - t0
    finally:
        gc.enable()
    return out * 1e-3, state.nominal[0:4].copy()


def time_filterpy(flight: Flight, params: EkfParams) -> tuple[np.ndarray, np.ndarray]:
    frames = flight.frames
    ekf = FilterpyEkf(flight.known, frames[0].imu, params)
    for frame in frames[1:WARMUP_FRAMES]:
        ekf.step(frame)
    ekf = FilterpyEkf(flight.known, frames[0].imu, params)
    out = np.empty(len(frames) - 1)
    clock = time.perf_counter_ns
    gc.collect()
    gc.disable()
    try:
        for i, frame in enumerate(frames[1:]):
            t0 = clock()
            ekf.step(frame)
            out[i] = clock() - t0
    finally:
        gc.enable()
    return out * 1e-3, ekf.q.copy()


def time_call(fn: Callable[[], object], n: int = 2000) -> float:
    """Median of n single-call timings, us."""
    clock = time.perf_counter_ns
    samples = []
    for _ in range(n):
        t0 = clock()
        fn()
        samples.append(clock() - t0)
    return statistics.median(samples) * 1e-3


def filterpy_functional_costs() -> dict[str, float]:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(N_ERR, N_ERR))
    P, F, Q, x = a @ a.T + np.eye(N_ERR), np.eye(N_ERR), np.eye(N_ERR) * 1e-6, np.zeros(N_ERR)
    out = {"predict_us": time_call(lambda: fp_predict(x, P, F, Q))}
    for m in (1, 2, 3, 6):
        H, R = rng.normal(size=(m, N_ERR)), np.eye(m)
        z = rng.normal(size=m)
        out[f"update_dim{m}_us"] = time_call(lambda H=H, R=R, z=z: fp_update(x, P, z, R, H))
    return out


def frame_kinds(frames: list[SensorFrame]) -> dict[str, np.ndarray]:
    gps = np.array([f.gps is not None for f in frames[1:]])
    air = np.array([f.baro is not None for f in frames[1:]])
    return {"imu_only": ~air & ~gps, "imu_air": air & ~gps, "imu_air_gps": gps}


def summary(samples: np.ndarray) -> dict[str, float]:
    return {
        "median_us": float(np.median(samples)),
        "p99_us": float(np.percentile(samples, 99)),
        "mean_us": float(np.mean(samples)),
    }


def run(args: argparse.Namespace) -> dict:
    params = load_autopilot_config().estimator
    flight = coordinated_turn(args.seconds, seed=1)
    kinds = frame_kinds(flight.frames)
    print(
        f"{len(flight.frames) - 1} frames per round ({args.seconds:g} s at 250 Hz); "
        "compiling/loading kernels ...",
        flush=True,
    )
    time_ours(coordinated_turn(2.0, seed=2), params)
    times: dict[str, list[np.ndarray]] = {"ours": [], "filterpy": []}
    attitude = {}
    for i in range(args.rounds):
        for key, fn in (("ours", time_ours), ("filterpy", time_filterpy)):
            t, attitude[key] = fn(flight, params)
            times[key].append(t)
        print(
            f"  round {i + 1}/{args.rounds}: ours median {np.median(times['ours'][-1]):6.1f} us"
            f"  filterpy median {np.median(times['filterpy'][-1]):7.1f} us",
            flush=True,
        )
    figures: dict = {
        "seconds": args.seconds,
        "rounds": args.rounds,
        "frames_per_round": len(flight.frames) - 1,
    }
    for key in times:
        all_t = np.concatenate(times[key])
        per_kind = {
            k: summary(np.concatenate([t[m] for t in times[key]])) for k, m in kinds.items()
        }
        figures[key] = {"all": summary(all_t), **per_kind}
    figures["ratio_median"] = (
        figures["filterpy"]["all"]["median_us"] / figures["ours"]["all"]["median_us"]
    )
    figures["ratio_p99"] = figures["filterpy"]["all"]["p99_us"] / figures["ours"]["all"]["p99_us"]
    dq = abs(float(np.dot(attitude["ours"], attitude["filterpy"])))
    figures["final_attitude_difference_deg"] = math.degrees(2 * math.acos(min(1.0, dq)))
    figures["filterpy_functional"] = filterpy_functional_costs()
    import filterpy
    import numba

    figures["versions"] = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "filterpy": filterpy.__version__,
    }
    return figures


def print_report(fig: dict) -> None:
    print()
    print(
        f"EKF step per IMU frame, {fig['rounds']} rounds x {fig['frames_per_round']} frames "
        "(us; 80 % IMU only, 16 % + mag/baro/pitot/vanes, 4 % + GPS as well)"
    )
    print(
        f"  {'':<22}{'median':>9}{'p99':>9}{'mean':>9}   median by frame kind: "
        "imu / +air / +air+gps"
    )
    for key, label in (("ours", "ours (step)"), ("filterpy", "filterpy EKF (numpy)")):
        a = fig[key]["all"]
        kinds = " / ".join(
            f"{fig[key][k]['median_us']:.1f}" for k in ("imu_only", "imu_air", "imu_air_gps")
        )
        print(
            f"  {label:<22}{a['median_us']:>9.1f}{a['p99_us']:>9.1f}{a['mean_us']:>9.1f}   {kinds}"
        )
    print(
        f"  ratio filterpy / ours: median {fig['ratio_median']:.1f}x, p99 {fig['ratio_p99']:.1f}x"
    )
    print(
        f"  final attitudes of the two filters differ by "
        f"{fig['final_attitude_difference_deg']:.2e} deg"
    )
    fp = fig["filterpy_functional"]
    print(
        "filterpy functional calls, 22 states (median us): predict "
        f"{fp['predict_us']:.1f}; update dim 1/2/3/6: "
        + " / ".join(f"{fp[f'update_dim{m}_us']:.1f}" for m in (1, 2, 3, 6))
    )
    met = "MET" if fig["ours"]["all"]["median_us"] <= GOAL_MEDIAN_US else "NOT MET"
    print(
        f"Verdict: ours median {fig['ours']['all']['median_us']:.1f} us per IMU step; "
        f"goal <= {GOAL_MEDIAN_US:g} us is {met}."
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds", type=float, default=20.0, help="simulated seconds per round (default 20)"
    )
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the figures here")
    args = parser.parse_args(argv)
    if args.seconds < 3 or args.rounds < 1:
        parser.error("--seconds must be >= 3 and --rounds >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    figures = run(args)
    print_report(figures)
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
        print(f"Figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
