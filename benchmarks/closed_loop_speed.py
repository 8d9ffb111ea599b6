"""Speed of the in-process closed loop and of one controller step.

Flies the 20-s paper scenario in process (plant 1 kHz, control 250 Hz, truth feedback) for
both controllers, uncertainties off and on, through the compiled in-process loop
(:func:`gcs_tools.closed_loop.fly`, the one path every frame flies), reporting simulated
seconds per wall second (goal >= 300x real time, the truth loop's; ``offline_speed.py``
measures it by CPU time too, beside the EKF loop), then times the controller step kernels
alone, called from Python (median and p99 in microseconds; goal <= 20 us) on inputs
recorded from that flight.

Run from the repository root::

    python benchmarks/closed_loop_speed.py [--repeats 5] [--json PATH]
    python benchmarks/closed_loop_speed.py --duration-s 0.2 --repeats 1 --samples 50  # smoke
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

from autopilot.config import load_autopilot_config
from autopilot.control import attitude_controller, baseline_backstepping
from autopilot.control import layout as ct
from gcs_tools.closed_loop import fly, prepare
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config

GOAL_REALTIME = 300.0
GOAL_STEP_US = 20.0


def setups(uncertainty: bool, duration_s: float | None = None):
    scenario = load_scenario("paper").with_uncertainty(uncertainty)
    if duration_s is not None:
        scenario = dataclasses.replace(scenario, duration_s=duration_s)
    autopilot = load_autopilot_config(
        overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    plant = load_plant_config()
    return {c: prepare(scenario, c, plant, autopilot) for c in ("tsmc", "baseline")}


def time_scenario(setup, repeats: int) -> tuple[float, object]:
    fly(setup)  # warm: numba cache load
    rates, log = [], None
    for _ in range(repeats):
        log = fly(setup)
        rates.append(setup.scenario.duration_s / log.wall_s)
    return statistics.median(rates), log


def time_step(setup, log, samples: int = 5000) -> tuple[float, float]:
    """Median and p99 of the bare kernel call, on the flight's own inputs."""
    ap = setup.autopilot
    if setup.controller == "tsmc":
        kernel, init, gains = (
            attitude_controller.tsmc_step_kernel,
            attitude_controller.initial_state_kernel,
            ap.tsmc.packed,
        )
    else:
        kernel, init, gains = (
            baseline_backstepping.baseline_step_kernel,
            baseline_backstepping.initial_state_kernel,
            ap.baseline.packed,
        )
    model, coef = ap.onboard_model.packed, ap.onboard_model.morelli_coefficients
    inp = np.zeros(ct.N_INPUT)
    inp[ct.IN_ALPHA : ct.IN_R + 1] = log.truth[0, 0:8]
    inp[ct.IN_AIRSPEED] = log.truth[0, 8]
    inp[ct.IN_QBAR] = 16000.0
    inp[ct.IN_THROTTLE] = setup.trim.command.throttle_frac
    state = init(inp, gains, model, coef)
    times = []
    rows = np.linspace(0, len(log.time_s) - 1, samples).astype(int)
    for k in rows:
        inp[ct.IN_ALPHA : ct.IN_R + 1] = log.truth[k, 0:8]
        inp[ct.IN_AIRSPEED] = log.truth[k, 8]
        inp[ct.IN_TARGET] = log.target_rad[k]
        inp[ct.IN_SURFACE] = log.surface_rad[k]
        t0 = time.perf_counter_ns()
        state, _ = kernel(state, inp, 0.004, gains, model, coef)
        times.append(time.perf_counter_ns() - t0)
    us = np.array(times) * 1e-3
    return float(np.median(us)), float(np.percentile(us, 99))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="median of (5)")
    parser.add_argument(
        "--duration-s", type=float, help="simulated seconds per flight (the scenario's: 20)"
    )
    parser.add_argument(
        "--samples", type=int, default=5000, help="controller steps timed per case (5000)"
    )
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.samples < 1:
        parser.error("--repeats and --samples must be >= 1")
    figures: dict[str, dict] = {}
    for uncertainty in (False, True):
        for controller, setup in setups(uncertainty, args.duration_s).items():
            rate, log = time_scenario(setup, args.repeats)
            median_us, p99_us = time_step(setup, log, args.samples)
            key = f"{controller}, uncertainty {'on' if uncertainty else 'off'}"
            figures[key] = {
                "x_real_time": rate,
                "step_median_us": median_us,
                "step_p99_us": p99_us,
                "diverged": log.diverged,
            }
            print(
                f"{key:<28} scenario {rate:7.1f}x real time   controller step "
                f"median {median_us:5.2f} us, p99 {p99_us:5.2f} us",
                flush=True,
            )
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    worst_rate = min(f["x_real_time"] for f in figures.values())
    worst_step = max(f["step_median_us"] for f in figures.values())
    print(
        f"\nGoal >= {GOAL_REALTIME:g}x real time: slowest run {worst_rate:.1f}x -> "
        f"{'MET' if worst_rate >= GOAL_REALTIME else 'NOT MET'}"
    )
    print(
        f"Goal controller step <= {GOAL_STEP_US:g} us: slowest median {worst_step:.2f} us -> "
        f"{'MET' if worst_step <= GOAL_STEP_US else 'NOT MET'}"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
