"""Campaign throughput: paper-scenario runs per hour on an embedded Dask cluster.

Truth and EKF feedback, 1 and 2 workers, the scaling ratio and the Dask overhead (the
share of worker time not spent flying), in one run, each goal printed beside its figure.
Beside the wall-clock figures, each run's CPU time in its worker (everything the worker
does for a row: configs, trim, flight, metrics) and the runs per hour that it gives with a
core per worker: on a loaded machine the wall clock measures the other work too. The load
average is printed with the figures::

    python benchmarks/campaign_throughput.py [--truth-runs 160] [--ekf-runs 32] [--repeats 3]

The default counts give each worker several seconds of flights: a truth run takes about
50 ms, and with 40 runs (the old default) two workers were done in a second, where the
start of the first task and the last one's tail made the scaling and the overhead noise.
"""

from __future__ import annotations

import argparse
import os
import time

from distributed import as_completed

from gcs_tools.campaign.runner import batch_size, fly_batch, open_client

GOAL_TRUTH_2W = 40_000.0  #: truth runs per hour with 2 workers
GOAL_SCALING = 1.8  #: 1 -> 2 workers
GOAL_OVERHEAD = 0.05  #: Dask share of the work


def _sample(feedback: str, controller: str, row: int, duration_s: float) -> dict:
    return {
        "scenario": "paper",
        "controller": controller,
        "feedback": feedback,
        "uncertainty": "on",
        "plant_config": None,
        "autopilot_config": None,
        "sensor_config": None,
        "seed": None,
        "rate_limits": True,
        "params": {"scenario.duration_s": duration_s},
        "row": row,
        "sample_index": row,
        "phase": "bench",
        "candidate": None,
    }


def measure(
    feedback: str, workers: int, runs: int, duration_s: float, repeats: int = 3
) -> dict[str, float]:
    """Runs per hour and overhead of ``runs`` runs on ``workers`` warm workers.

    The runs are flown ``repeats`` times on the same cluster and the repeat with the
    shortest wall time is reported (its overhead and CPU time with it): on a shared
    machine the other work only ever makes a repeat slower.
    """
    samples = [_sample(feedback, ("tsmc", "baseline")[i % 2], i, duration_s) for i in range(runs)]
    warm = [_sample(feedback, c, -1, 0.1) for c in ("tsmc", "baseline")]
    best: dict[str, float] | None = None
    with open_client(workers, None, warm) as client:
        size = batch_size(runs, workers)
        batches = [samples[i : i + size] for i in range(0, runs, size)]
        for _ in range(max(1, repeats)):
            t0 = time.perf_counter()
            futures = [client.submit(fly_batch, b, pure=False) for b in batches]
            flown = cpu = 0.0
            for future in as_completed(futures):
                results = future.result()
                flown += sum(r["task_s"] for r in results)
                cpu += sum(r["task_cpu_s"] for r in results)
                if any(r["error"] for r in results):
                    raise RuntimeError(next(r["error"] for r in results if r["error"]))
            wall = time.perf_counter() - t0
            if best is None or wall < best["wall_s"]:
                best = {
                    "runs_per_hour": runs / wall * 3600.0,
                    "cpu_per_run_s": cpu / runs,
                    "cpu_runs_per_hour": workers * 3600.0 * runs / cpu,
                    "overhead": 1.0 - flown / (wall * workers),
                    "wall_s": wall,
                    "batch": size,
                }
    assert best is not None
    return best


def main() -> None:
    """Measure and print."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--truth-runs", type=int, default=160)
    parser.add_argument("--ekf-runs", type=int, default=32)
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--repeats", type=int, default=3, help="best of (3)")
    args = parser.parse_args()
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()), flush=True)
    results = {}
    for feedback, runs in (("truth", args.truth_runs), ("ekf", args.ekf_runs)):
        for workers in (1, 2):
            r = measure(feedback, workers, runs, args.duration_s, args.repeats)
            results[feedback, workers] = r
            print(
                f"{feedback:5s} {workers} worker(s): {r['runs_per_hour']:9.0f} runs/h "
                f"({runs} runs in {r['wall_s']:.1f} s, batch {r['batch']}), "
                f"Dask overhead {100 * r['overhead']:.1f} %; "
                f"{1e3 * r['cpu_per_run_s']:.0f} ms CPU a run "
                f"-> {r['cpu_runs_per_hour']:.0f} runs/h with a core per worker",
                flush=True,
            )
    print(f"paper scenario, {args.duration_s:g} s simulated per run, best of {args.repeats}")
    for feedback in ("truth", "ekf"):
        one, two = results[feedback, 1], results[feedback, 2]
        ratio = two["runs_per_hour"] / one["runs_per_hour"]
        overhead = max(one["overhead"], two["overhead"])
        goal = f" (goal >= {GOAL_TRUTH_2W:.0f})" if feedback == "truth" else " (no goal)"
        print(
            f"{feedback}: 2 workers {two['runs_per_hour']:.0f} runs/h{goal}; "
            f"{two['cpu_runs_per_hour']:.0f} runs/h by CPU time"
        )
        print(f"{feedback}: scaling 1 -> 2 workers {ratio:.2f}x (goal >= {GOAL_SCALING})")
        print(
            f"{feedback}: Dask overhead {100 * overhead:.1f} % "
            f"(goal <= {100 * GOAL_OVERHEAD:.0f} %)"
        )
    print("load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


if __name__ == "__main__":
    main()
