"""Speed of ``f16-sitl offline``: the truth loop, the EKF loop on both links, and start-up.

In one run, on the 20-s paper scenario (TSMC, uncertainties on; plant 1 kHz, control
250 Hz), each flight through the one compiled in-process loop
(:func:`gcs_tools.offline.loop.fly_span`, flown by :func:`gcs_tools.offline.run.fly_offline`):

1. the truth-feedback loop (:func:`gcs_tools.closed_loop.fly`), goal >= 300x real time;
2. the same truth flight entered from Python once per frame (``OfflineRun.fly(k, k + 1)``,
   the same numbers): what the call from Python into the compiled loop costs a frame, the
   best a loop through Python per frame could do;
3. the EKF loop (:func:`gcs_tools.estimated_loop.fly_estimated`) on the values link
   (``wire="equivalent"``: each message's values make the wire's round trip), goal >= 100x
   real time, beside the same loop through real MAVLink bytes (``wire="bytes"``: packed
   and parsed), which flies the same numbers;
4. a fresh process's start-up (a subprocess): imports, configs and trim (which loads the
   plant's compiled kernels from the numba cache), loading the flight kernels, and the
   first frame flown.

There is no Python per-frame flight to compare with any more: every frame, offline and in
the two processes, flies the one compiled path (the ``reference=True`` ``fly_frame`` loops
are gone), so the ratios printed are between the compiled loop and its own entry per frame,
and between the two links of the EKF loop.

Each flight is timed by wall clock and by the process's CPU time (``time.process_time``,
less sensitive to other work on a loaded machine); the best of the repeats is reported,
and the ratios between the loops are taken within the run. Run from the repository root::

    python benchmarks/offline_speed.py [--repeats 5] [--startup-rounds 3] [--json PATH]
    python benchmarks/offline_speed.py --duration-s 0.2 --repeats 1 --startup-rounds 1  # smoke
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, frame_plan, prepare, truth_law
from gcs_tools.estimated_loop import fly_estimated
from gcs_tools.offline import loop
from gcs_tools.offline.run import start_run
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
from sitl_plant.sensor_config import load_sensor_config

GOAL_TRUTH_X = 300.0
GOAL_EKF_X = 100.0

_STARTUP = r"""
import sys, time
t0 = time.perf_counter()
import dataclasses, json
import numpy as np

from autopilot.config import load_autopilot_config
from gcs_tools.closed_loop import fly, prepare
from gcs_tools.scenario import load_scenario
from sitl_plant.config import load_plant_config
t1 = time.perf_counter()
scenario = load_scenario("paper").with_uncertainty(True)
autopilot = load_autopilot_config(overrides={"onboard_model.loading": scenario.autopilot_loading})
setup = prepare(scenario, "tsmc", load_plant_config(), autopilot)
t2 = time.perf_counter()
one = dataclasses.replace(setup, scenario=dataclasses.replace(scenario, duration_s=0.004))
log = fly(one)
t3 = time.perf_counter()
t4 = time.perf_counter()
import gcs_tools.sitl  # the rest of f16-sitl's imports (reports and Rerun: lazily, not here)
t5 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "trim_s": t2 - t1,
                  "kernels_and_first_frame_s": t3 - t2 - log.wall_s,
                  "first_frame_s": log.wall_s, "before_first_step_s": t3 - t0 - log.wall_s,
                  "cli_import_s": t5 - t4}))
"""


def best_of(repeats: int, flight) -> tuple[dict[str, float], np.ndarray]:
    """Best wall and CPU seconds of ``repeats`` flights (after one to load the kernels).

    Also the true states the last one recorded (one row per frame).
    """
    flight()
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        truth = flight()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return {"wall_s": min(wall), "cpu_s": min(cpu)}, truth


def span_per_frame(setup, n: int):
    """The truth flight of :func:`fly` (``n`` frames), entering the compiled loop per frame."""
    _, schedule = frame_plan(setup, truth_law(setup))

    def run() -> np.ndarray:
        flight = start_run(setup, schedule, n, "truth")
        k, code = 0, loop.DONE
        while k < n:
            k, code = flight.fly(k, k + 1)
            if code == loop.DIVERGED:
                break
        return flight.log(k, code == loop.DIVERGED, 0.0).records.truth

    return run


def startup(rounds: int) -> dict[str, float]:
    """Best (by time before the first step) of ``rounds`` fresh interpreters."""
    runs = []
    for _ in range(rounds):
        w0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _STARTUP], capture_output=True, text=True, check=True
        )
        figures = json.loads(done.stdout.strip().splitlines()[-1])
        figures["process_s"] = time.perf_counter() - w0
        runs.append(figures)
    return min(runs, key=lambda f: f["before_first_step_s"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="best of (5)")
    parser.add_argument("--startup-rounds", type=int, default=3, help="fresh processes (3)")
    parser.add_argument(
        "--duration-s", type=float, help="simulated seconds per flight (the scenario's: 20)"
    )
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.startup_rounds < 1:
        parser.error("--repeats and --startup-rounds must be >= 1")
    scenario = load_scenario("paper").with_uncertainty(True)
    if args.duration_s is not None:
        scenario = dataclasses.replace(scenario, duration_s=args.duration_s)
    autopilot = load_autopilot_config(
        overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    setup = prepare(scenario, "tsmc", load_plant_config(), autopilot)
    sensors = load_sensor_config()
    flight_s = scenario.duration_s
    frames, _ = frame_plan(setup, truth_law(setup))
    loops = {
        "truth": lambda: fly(setup).truth,
        "truth, a span per frame": span_per_frame(setup, frames),
        "ekf, values link": lambda: fly_estimated(setup, sensors.params, sensors.seed).loop.truth,
        "ekf, MAVLink bytes": lambda: (
            fly_estimated(setup, sensors.params, sensors.seed, wire="bytes").loop.truth
        ),
    }
    figures: dict[str, dict[str, float]] = {}
    truths: dict[str, np.ndarray] = {}
    print(f"{flight_s:g} s of the paper scenario (tsmc, uncertainties on), best of {args.repeats}")
    for name, flight in loops.items():
        f, truths[name] = best_of(args.repeats, flight)
        f["x_real_time_wall"] = flight_s / f["wall_s"]
        f["x_real_time_cpu"] = flight_s / f["cpu_s"]
        figures[name] = f
        print(
            f"  {name:<24} {f['wall_s']:6.3f} s wall ({f['x_real_time_wall']:6.1f}x real time)"
            f"   {f['cpu_s']:6.3f} s CPU ({f['x_real_time_cpu']:6.1f}x)",
            flush=True,
        )
    truth, per_frame = figures["truth"], figures["truth, a span per frame"]
    same = {
        pair: np.array_equal(truths[pair[0]], truths[pair[1]], equal_nan=True)
        for pair in (
            ("truth", "truth, a span per frame"),
            ("ekf, values link", "ekf, MAVLink bytes"),
        )
    }
    figures["same_numbers"] = {" / ".join(pair): bool(v) for pair, v in same.items()}
    print(
        f"  the same truth flight entered from Python once a frame takes "
        f"{per_frame['cpu_s'] / truth['cpu_s']:.2f}x the CPU of the loop compiled whole "
        f"({1e6 * (per_frame['cpu_s'] - truth['cpu_s']) / frames:+.1f} us a frame for the "
        f"call; the same numbers: {same['truth', 'truth, a span per frame']})"
    )
    fast, slow = figures["ekf, values link"], figures["ekf, MAVLink bytes"]
    print(
        f"  the EKF loop on the values link (the same numbers: "
        f"{same['ekf, values link', 'ekf, MAVLink bytes']}) is "
        f"{slow['cpu_s'] / fast['cpu_s']:.2f}x faster than through MAVLink bytes (CPU), "
        f"{slow['wall_s'] / fast['wall_s']:.2f}x (wall)"
    )
    s = startup(args.startup_rounds)
    figures["startup"] = s
    print(
        f"fresh process: import {s['import_s']:.2f} s, configs and trim (plant kernels from "
        f"the cache) {s['trim_s']:.2f} s, flight kernels {s['kernels_and_first_frame_s']:.2f} "
        f"s -> {s['before_first_step_s']:.2f} s before the first step "
        f"; f16-sitl's own module adds {s['cli_import_s']:.2f} s of imports (reports, "
        "figures and Rerun are imported by the subcommands that use them) "
        f"({s['process_s']:.2f} s for the whole process, interpreter included)"
    )
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    for goal, name, x in ((GOAL_TRUTH_X, "truth", truth), (GOAL_EKF_X, "ekf, values link", fast)):
        best = max(x["x_real_time_wall"], x["x_real_time_cpu"])
        print(
            f"Goal {name} >= {goal:g}x real time: {x['x_real_time_wall']:.1f}x wall, "
            f"{x['x_real_time_cpu']:.1f}x CPU -> {'MET' if best >= goal else 'NOT MET'}"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
