"""How fast the plant core runs, side by side with JSBSim's own F-16.

Both aircraft are trimmed straight and level at 200 m/s true airspeed and 4000 m, then
stepped at 1 kHz. The figure of merit is simulated seconds per wall-clock second
(higher is faster; 1.0 is real time). Three paths are timed, in interleaved rounds
(ours, JSBSim, ours batched, then again) so that noise from a shared machine falls on
all of them alike; each side reports the median of its rounds:

* JSBSim: one ``fdm.run()`` per 1 ms step;
* ours, per step call: one ``step(state, command, model, 1)`` per 1 ms step, the fair
  counterpart of one ``fdm.run()`` per step;
* ours, batched: one ``rk4_advance`` call for a whole round (no Python per step).

It also measures, in fresh subprocesses, the start-up costs: the import time, the model
load time (``build_model`` / ``FGFDMExec`` + ``load_model('f16')``) and the first step
(for ours, the numba cache load, or the compile when the cache is cold).

Run from the repository root::

    python benchmarks/plant_speed.py                 # 5 rounds of 20 simulated s
    python benchmarks/plant_speed.py --seconds 5 --rounds 3 --json speed.json
    python benchmarks/plant_speed.py --seconds 0.1 --rounds 1 --startup-runs 1  # smoke

JSBSim comes with the ``bench`` extra: ``pip install '.[bench]'``.
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

FT = 0.3048  #: metres per foot
AIRSPEED_M_S = 200.0
ALTITUDE_M = 4000.0
DT_S = 0.001  #: 1 kHz, the plant's own step
GOAL_RATIO = 2.0  #: ours (per step call) should be at least this many times JSBSim
WARMUP_STEPS = 1000
STEPS_PER_CONTROL = 4  #: plant steps per 250 Hz control period
REPO_ROOT = Path(__file__).resolve().parents[1]

# Start-up probes, each run in a fresh interpreter; they print one JSON line.
_OURS_STARTUP = """
import json, time
t0 = time.perf_counter()
import sitl_plant.config, sitl_plant.simulation.model, sitl_plant.trim.solver
t1 = time.perf_counter()
from sitl_plant.config import build_model, load_plant_config
from sitl_plant.dynamics.integrate import advance_packed
from sitl_plant.messages import ActuatorCommand
from sitl_plant.simulation.model import FlightCondition, state_from_condition, step
model = build_model(load_plant_config())
t2 = time.perf_counter()
state = state_from_condition(FlightCondition(
    200.0, 0.03, 0.0, 0.0, 0.03, 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, -4000.0), 20.0,
    (0.0, 0.0, 0.0)))
step(state, ActuatorCommand(0.0, 0.0, 0.0, 0.2), model, 1)
t3 = time.perf_counter()
stats = getattr(advance_packed, "stats", None)  # (none under NUMBA_DISABLE_JIT=1)
kind = "numba disabled" if stats is None else (
    "numba cache load" if sum(stats.cache_hits.values()) else "numba compile")
print(json.dumps({"import_s": t1 - t0, "load_s": t2 - t1, "first_step_s": t3 - t2,
                  "first_step_kind": kind}))
"""

_JSBSIM_STARTUP = """
import json, time
t0 = time.perf_counter()
import jsbsim
t1 = time.perf_counter()
fdm = jsbsim.FGFDMExec(None)
fdm.set_debug_level(0)
fdm.load_model("f16")
t2 = time.perf_counter()
fdm.set_dt(0.001)
fdm["ic/vt-fps"] = 200.0 / 0.3048
fdm["ic/h-sl-ft"] = 4000.0 / 0.3048
fdm.run_ic()
fdm.run()
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "load_s": t2 - t1, "first_step_s": t3 - t2,
                  "first_step_kind": "run_ic + first run()"}))
"""


def jsbsim_available() -> bool:
    return importlib.util.find_spec("jsbsim") is not None


def quiet_jsbsim_env() -> dict[str, str]:
    """The environment with JSBSim's banner and console chatter switched off."""
    return {**os.environ, "JSBSIM_DEBUG": "0"}


# --------------------------------------------------------------------------- start-up


def probe_startup(code: str) -> dict:
    """Run one start-up probe in a fresh interpreter and return its figures."""
    done = subprocess.run(
        [sys.executable, "-c", code],
        cwd=REPO_ROOT,
        env=quiet_jsbsim_env(),
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def median_startup(code: str, runs: int) -> dict:
    """Median of each start-up figure over ``runs`` fresh interpreters."""
    probes = [probe_startup(code) for _ in range(runs)]
    keys = ("import_s", "load_s", "first_step_s")
    figures = {k: statistics.median(p[k] for p in probes) for k in keys}
    figures["first_step_kind"] = probes[0]["first_step_kind"]
    figures["runs"] = runs
    return figures


# --------------------------------------------------------------------------- the aircraft


class OursPlant:
    """Our F-16, trimmed at the benchmark condition; keeps flying across rounds."""

    def __init__(self) -> None:
        from sitl_plant.config import build_model, load_plant_config
        from sitl_plant.trim.solver import TrimRequest, trim

        self.model = build_model(load_plant_config())
        result = trim(TrimRequest(airspeed_m_s=AIRSPEED_M_S, altitude_m=ALTITUDE_M), self.model)
        self.trim_note = f"trimmed (residual {result.residual:.1e})"
        self.state = result.state()
        self.command = result.command
        self.u = self.command.validated_array()
        self.dt_s = self.model.step_us * 1e-6
        if abs(self.dt_s - DT_S) > 1e-12:
            raise SystemExit(f"configs/plant.toml steps at {self.model.step_us} us, not 1000 us")

    def run_per_step(self, n_steps: int) -> None:
        """One Python ``step`` call per integration step."""
        from sitl_plant.simulation.model import step

        state, command, model = self.state, self.command, self.model
        for _ in range(n_steps):
            state = step(state, command, model, 1)
        self.state = state

    def run_per_control_period(self, n_steps: int) -> None:
        """One ``step`` call per 250 Hz control period (4 integration steps), as the
        closed loop and the SITL plant call it."""
        from sitl_plant.simulation.model import step

        state, command, model = self.state, self.command, self.model
        for _ in range(n_steps // STEPS_PER_CONTROL):
            state = step(state, command, model, STEPS_PER_CONTROL)
        self.state = state

    def run_batched(self, n_steps: int) -> None:
        """All steps in one call of the compiled kernel."""
        from sitl_plant.dynamics.integrate import rk4_advance
        from sitl_plant.messages import PlantState

        m = self.model
        x = rk4_advance(
            self.state.x,
            self.u,
            self.state.time_s,
            self.dt_s,
            n_steps,
            m.params,
            m.tables,
            m.engine,
        )
        self.state = PlantState(
            self.state.time_us + n_steps * m.step_us, x, self.state.envelope_exceeded
        )

    def flight(self) -> tuple[float, float, float]:
        """(simulated time s, true airspeed m/s, altitude m) now."""
        s = self.state
        return s.time_s, float(np.linalg.norm(s.velocity_b_m_s)), float(-s.position_ned_m[2])


class JSBSimPlant:
    """JSBSim's own F-16 from the package's data, trimmed at the benchmark condition."""

    def __init__(self) -> None:
        os.environ["JSBSIM_DEBUG"] = "0"  # read by FGFDMExec's constructor: no banner
        import jsbsim

        self.version = jsbsim.__version__
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        if not fdm.load_model("f16"):
            raise SystemExit("JSBSim could not load its f16 model")
        fdm.set_dt(DT_S)
        fdm["ic/vt-fps"] = AIRSPEED_M_S / FT
        fdm["ic/h-sl-ft"] = ALTITUDE_M / FT
        fdm["propulsion/set-running"] = -1  # all engines running, as in our trim
        fdm.run_ic()
        try:
            fdm["simulation/do_simple_trim"] = 1
            self.trim_note = "trimmed (do_simple_trim)"
        except Exception as exc:  # jsbsim.TrimFailureError; the timing is still valid
            self.trim_note = f"trim failed ({type(exc).__name__}); flying the untrimmed IC"
        self.fdm = fdm

    def run_per_step(self, n_steps: int) -> None:
        """One ``fdm.run()`` per integration step."""
        run = self.fdm.run
        for _ in range(n_steps):
            run()

    def flight(self) -> tuple[float, float, float]:
        """(simulated time s, true airspeed m/s, altitude m) now."""
        f = self.fdm
        return f["simulation/sim-time-sec"], f["velocities/vt-fps"] * FT, f["position/h-sl-ft"] * FT


# --------------------------------------------------------------------------- timing


def sim_rate(run, n_steps: int) -> tuple[float, float]:
    """Simulated seconds per wall second, and per CPU second, of ``run(n_steps)``.

    The CPU rate (``time.process_time``) counts only this process's own time, so it is
    the less disturbed by other work on a shared machine.
    """
    gc.collect()
    t0, c0 = time.perf_counter(), time.process_time()
    run(n_steps)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return n_steps * DT_S / wall, n_steps * DT_S / max(cpu, 1e-9)


def interleaved_rounds(
    ours: OursPlant, theirs: JSBSimPlant, seconds: float, rounds: int
) -> dict[str, list[float]]:
    """Time every path once per round, in turn, and collect the rates."""
    n_steps = round(seconds / DT_S)
    paths = {
        "ours_step": ours.run_per_step,
        "jsbsim": theirs.run_per_step,
        "ours_control": ours.run_per_control_period,
        "ours_batched": ours.run_batched,
    }
    for run in paths.values():
        run(WARMUP_STEPS)
    rates: dict[str, list[float]] = {key: [] for key in paths}
    rates.update({f"{key}_cpu": [] for key in paths})
    for i in range(rounds):
        for key, run in paths.items():
            wall, cpu = sim_rate(run, n_steps)
            rates[key].append(wall)
            rates[f"{key}_cpu"].append(cpu)
        print(
            f"  round {i + 1}/{rounds}: "
            + "  ".join(f"{key} {rates[key][-1]:7.1f}" for key in paths)
            + "  sim s per wall s; ours_step/jsbsim per CPU s "
            + f"{rates['ours_step_cpu'][-1] / rates['jsbsim_cpu'][-1]:.2f}x",
            flush=True,
        )
    return rates


# --------------------------------------------------------------------------- report


def verdict(ratio: float, ratio_cpu: float) -> str:
    met = "MET" if min(ratio, ratio_cpu) >= GOAL_RATIO else "NOT MET"
    return (
        f"Verdict: ours per step call runs at {ratio:.2f}x JSBSim (wall), {ratio_cpu:.2f}x "
        f"(CPU time); goal ours >= {GOAL_RATIO:g}x JSBSim on both is {met}."
    )


def print_report(figures: dict) -> None:
    med, ratio, start = figures["median"], figures["ratio_vs_jsbsim"], figures["startup"]
    print()
    print(
        f"Speed at 1 kHz, median of {figures['rounds']} rounds of {figures['seconds']:g} "
        "simulated s (x real time = simulated s per wall s)"
    )
    print(f"  {'path':<32}{'x real time':>12}{'vs JSBSim':>11}{'CPU: x rt':>11}{'vs JSBSim':>11}")
    rows = (
        ("JSBSim f16, fdm.run() per step", "jsbsim"),
        ("ours, step() per step", "ours_step"),
        ("ours, step() per 4-step period", "ours_control"),
        ("ours, batched rk4_advance", "ours_batched"),
    )
    for label, key in rows:
        cpu = f"{key}_cpu"
        print(
            f"  {label:<32}{med[key]:>12.1f}{ratio[key]:>10.2f}x"
            f"{med[cpu]:>11.1f}{ratio[cpu]:>10.2f}x"
        )
    print()
    print(f"Start-up, fresh interpreter, median of {start['ours']['runs']} runs (ms)")
    print(f"  {'':<10}{'import':>9}{'model load':>12}{'first step':>12}  first step is")
    for label, key in (("ours", "ours"), ("JSBSim", "jsbsim")):
        ms = {k: 1e3 * start[key][k] for k in ("import_s", "load_s", "first_step_s")}
        print(
            f"  {label:<10}{ms['import_s']:>9.1f}{ms['load_s']:>12.1f}"
            f"{ms['first_step_s']:>12.1f}  {start[key]['first_step_kind']}"
        )
    print()
    print("Flight after all rounds and warm-up (sim time s, airspeed m/s, altitude m):")
    for label, key in (("ours", "ours"), ("JSBSim", "jsbsim")):
        t, v, h = figures["flight"][key]
        print(f"  {label:<8}{t:8.1f}{v:9.2f}{h:9.1f}   {figures['trim'][key]}")
    print()
    print(verdict(ratio["ours_step"], ratio["ours_step_cpu"]))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds",
        type=float,
        default=20.0,
        help="simulated seconds per round and path (default 20)",
    )
    parser.add_argument(
        "--rounds",
        type=int,
        default=5,
        help="interleaved rounds; each side reports its median (default 5)",
    )
    parser.add_argument(
        "--startup-runs",
        type=int,
        default=3,
        help="fresh interpreters per start-up measurement (default 3)",
    )
    parser.add_argument("--json", type=Path, metavar="PATH", help="also write the figures here")
    args = parser.parse_args(argv)
    if args.seconds <= 0 or args.rounds < 1 or args.startup_runs < 1:
        parser.error("--seconds must be > 0, --rounds and --startup-runs >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if not jsbsim_available():
        print(
            "JSBSim is not installed; install the benchmark extra from the repository root:\n"
            "    pip install '.[bench]'",
            file=sys.stderr,
        )
        return 2

    print("Start-up probes ...", flush=True)
    startup = {
        "ours": median_startup(_OURS_STARTUP, args.startup_runs),
        "jsbsim": median_startup(_JSBSIM_STARTUP, args.startup_runs),
    }

    print(f"Trimming both at {AIRSPEED_M_S:g} m/s, {ALTITUDE_M:g} m ...", flush=True)
    ours, theirs = OursPlant(), JSBSimPlant()
    rates = interleaved_rounds(ours, theirs, args.seconds, args.rounds)

    median = {k: statistics.median(v) for k, v in rates.items()}
    import numba

    figures = {
        "seconds": args.seconds,
        "rounds": args.rounds,
        "dt_s": DT_S,
        "airspeed_m_s": AIRSPEED_M_S,
        "altitude_m": ALTITUDE_M,
        "rates_sim_s_per_wall_s": rates,
        "median": median,
        "ratio_vs_jsbsim": {
            k: v / median["jsbsim_cpu" if k.endswith("_cpu") else "jsbsim"]
            for k, v in median.items()
        },
        "goal_ratio": GOAL_RATIO,
        "goal_met": min(
            median["ours_step"] / median["jsbsim"], median["ours_step_cpu"] / median["jsbsim_cpu"]
        )
        >= GOAL_RATIO,
        "startup": startup,
        "flight": {"ours": ours.flight(), "jsbsim": theirs.flight()},
        "trim": {"ours": ours.trim_note, "jsbsim": theirs.trim_note},
        "versions": {
            "python": platform.python_version(),
            "numba": numba.__version__,
            "numpy": np.__version__,
            "jsbsim": theirs.version,
        },
    }
    print_report(figures)
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
        print(f"Figures written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
