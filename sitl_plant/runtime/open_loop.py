"""Open-loop flight from a trim, written as a run folder (a shell: it writes files)."""

from __future__ import annotations

import csv
import json
import math
import time
from pathlib import Path
from typing import TextIO

from sitl_plant.messages import ActuatorCommand
from sitl_plant.simulation.model import PlantModel, compute_outputs, step
from sitl_plant.trim.solver import TrimResult

_COLUMNS = (
    "time_s",
    "alpha_deg",
    "beta_deg",
    "phi_deg",
    "theta_deg",
    "psi_deg",
    "p_deg_s",
    "q_deg_s",
    "r_deg_s",
    "airspeed_m_s",
    "altitude_m",
    "qbar_pa",
    "mach",
    "nz_g",
    "elevator_deg",
    "aileron_deg",
    "rudder_deg",
    "power_pct",
)
_SAMPLE_EVERY_US = 20_000


def fly_open_loop(
    result: TrimResult,
    model: PlantModel,
    duration_s: float,
    out_dir: Path,
    elevator_step_rad: float = 0.0,
    config_text: str = "",
    progress: TextIO | None = None,
) -> dict[str, object]:
    """Fly the trim command (plus an optional elevator step at 1 s) and log at 50 Hz.

    Parameters
    ----------
    result : TrimResult
        Trim to start from.
    model : PlantModel
        Plant model.
    duration_s : float
        Simulated duration, s.
    out_dir : Path
        Run folder; ``trajectory.csv``, ``summary.json`` and ``plant.toml`` are written.
    elevator_step_rad : float
        Elevator step added to the trim at t = 1 s, rad.
    config_text : str
        The plant config in use, copied into the run folder.
    progress : TextIO, optional
        Where to show progress.

    Returns
    -------
    dict
        Summary: start and end airspeed, altitude, alpha, and the wall time.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "plant.toml").write_text(config_text)
    state, trim_cmd = result.state(), result.command
    n_total = int(round(duration_s * 1e6 / model.step_us))
    per_sample = _SAMPLE_EVERY_US // model.step_us
    wall0 = time.perf_counter()
    first = compute_outputs(state, trim_cmd, model)
    with (out_dir / "trajectory.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(_COLUMNS)
        for k in range(0, n_total + 1, per_sample):
            cmd = (
                trim_cmd
                if state.time_us < 1_000_000
                else ActuatorCommand(
                    trim_cmd.elevator_rad + elevator_step_rad,
                    trim_cmd.aileron_rad,
                    trim_cmd.rudder_rad,
                    trim_cmd.throttle_frac,
                )
            )
            y = compute_outputs(state, cmd, model)
            s = state.surfaces_rad
            writer.writerow(
                [
                    f"{state.time_s:.3f}",
                    *(
                        f"{math.degrees(a):.6f}"
                        for a in (
                            y.alpha_rad,
                            y.beta_rad,
                            y.phi_rad,
                            y.theta_rad,
                            y.psi_rad,
                            y.p_rad_s,
                            y.q_rad_s,
                            y.r_rad_s,
                        )
                    ),
                    f"{y.airspeed_m_s:.4f}",
                    f"{y.altitude_m:.3f}",
                    f"{y.qbar_pa:.2f}",
                    f"{y.mach:.5f}",
                    f"{y.load_factor_normal_g:.5f}",
                    *(f"{math.degrees(a):.5f}" for a in s),
                    f"{state.power_pct:.4f}",
                ]
            )
            if progress is not None and k % (per_sample * 50) == 0:
                print(
                    f"\rflying open loop: {state.time_s:6.2f} / {duration_s:.2f} s",
                    end="",
                    file=progress,
                    flush=True,
                )
            if k < n_total:
                state = step(state, cmd, model, min(per_sample, n_total - k))
    if progress is not None:
        print(file=progress)
    last = compute_outputs(state, trim_cmd, model)
    summary = {
        "duration_s": duration_s,
        "wall_s": time.perf_counter() - wall0,
        "airspeed_m_s": [first.airspeed_m_s, last.airspeed_m_s],
        "altitude_m": [first.altitude_m, last.altitude_m],
        "alpha_deg": [math.degrees(first.alpha_rad), math.degrees(last.alpha_rad)],
        "envelope_exceeded": state.envelope_exceeded,
        "run_folder": str(out_dir),
    }
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
