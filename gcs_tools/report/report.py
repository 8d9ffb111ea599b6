"""A report of SITL run folders: the paper's figures, the metrics table, one ``.rrd`` per run.

Each run folder's ``run.json`` says what the run stands for: TSMC without uncertainties is
the ``"nominal"`` run of Figs. 1-3; TSMC and the backstepping baseline with uncertainties
are the ``"tsmc"`` and ``"baseline"`` runs of Figs. 4-9. Any other run (the baseline
without uncertainties) still gets its table rows and recording.

Output layout::

    out_dir/figures/fig1_alpha.png ... fig9_rudder.png, fig10_command_psd.png
    out_dir/metrics_table.json, out_dir/metrics_table.md
    out_dir/recordings/<run name>.rrd (and compare.rrd: several runs in one recording)
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from gcs_tools.replay.flight_series import load_flight_series
from gcs_tools.replay.replay import read_run_info
from gcs_tools.report import figures, rerun_log, tables

ROLE_BASELINE_NOMINAL = "baseline_nominal"  #: baseline without uncertainties (no figure)
_BASELINE_NAMES = ("baseline", "backstepping")


@dataclass(frozen=True, slots=True)
class ReportRun:
    """One run folder as the report sees it."""

    name: str  #: unique name in this report (the folder name, suffixed if repeated)
    run_dir: Path  #: the run folder
    role: str  #: "nominal", "tsmc", "baseline" or "baseline_nominal"
    label: str  #: curve label in the figures


@dataclass(frozen=True, slots=True)
class ReportResult:
    """What :func:`write_report` wrote."""

    runs: tuple[ReportRun, ...]  #: the runs, in the order given
    #: PNG per figure key ("fig1_alpha" ... "fig9_rudder", then "fig10_command_psd")
    figures: dict[str, Path]
    skipped_figures: dict[str, str]  #: figure key to why it was not drawn
    notes: tuple[str, ...]  #: remarks on figures drawn with one controller only
    table_json: Path  #: metrics_table.json
    table_md: Path  #: metrics_table.md
    recordings: dict[str, Path]  #: .rrd per run name

    def summary(self) -> str:
        """Lines for the terminal: what was written and what was left out."""
        lines = [f"{run.name}: {run.role}" for run in self.runs]
        lines.append(f"{len(self.figures)} figures, {len(self.skipped_figures)} skipped")
        lines += [f"skipped {key}: {why}" for key, why in self.skipped_figures.items()]
        lines += list(self.notes)
        lines += [f"table: {self.table_json}, {self.table_md}"]
        lines += [f"recording: {path}" for path in self.recordings.values()]
        return "\n".join(lines)


COMPARE_RECORDING = "compare"  #: the recording of several runs together (recordings/compare.rrd)


def recording_name(run_name: str, role: str) -> str:
    """The name a run's Rerun recording has (its ``.rrd`` and its live stream alike)."""
    return f"{run_name} ({role})"


def run_role(run_info: dict) -> str:
    """The role of a run from its ``run.json`` contents.

    Parameters
    ----------
    run_info : dict
        ``controller`` ("tsmc", "baseline" or "backstepping") and ``uncertainty`` (a dict of
        switches, any of them on meaning "with uncertainties", or a bool).

    Returns
    -------
    str
        ``"nominal"``, ``"tsmc"``, ``"baseline"`` or ``"baseline_nominal"``.

    Raises
    ------
    ValueError
        If the controller is not one of those.
    """
    controller = str(run_info.get("controller", ""))
    unc = run_info.get("uncertainty", False)
    uncertain = any(bool(v) for v in unc.values()) if isinstance(unc, dict) else bool(unc)
    if controller == "tsmc":
        return figures.ROLE_TSMC if uncertain else figures.ROLE_NOMINAL
    if controller in _BASELINE_NAMES:
        return figures.ROLE_BASELINE if uncertain else ROLE_BASELINE_NOMINAL
    raise ValueError(f"run.json: unknown controller {controller!r}")


def _describe(run_dirs: Sequence[Path]) -> list[ReportRun]:
    roles, names, seen = [], [], Counter()
    for run_dir in run_dirs:
        info_path = run_dir / "run.json"
        if not info_path.exists():
            raise FileNotFoundError(f"{info_path}: no run.json in the run folder")
        info = read_run_info(run_dir)
        try:
            roles.append(run_role(info))
        except ValueError as exc:
            got = info.get("controller")
            raise ValueError(
                f"{info_path}: 'controller' must be tsmc, baseline or backstepping, got {got!r}"
            ) from exc
        seen[run_dir.name] += 1
        names.append(
            run_dir.name if seen[run_dir.name] == 1 else f"{run_dir.name}-{seen[run_dir.name]}"
        )
    per_role = Counter(roles)
    runs = []
    for run_dir, role, name in zip(run_dirs, roles, names, strict=True):
        base = figures.DEFAULT_LABELS.get(role, name)
        label = base if per_role[role] == 1 or base == name else f"{base} {name}"
        runs.append(ReportRun(name, run_dir, role, label))
    return runs


def _notes(runs: Sequence[ReportRun]) -> tuple[str, ...]:
    have = {run.role for run in runs}
    uncertain = {figures.ROLE_TSMC, figures.ROLE_BASELINE}
    missing = uncertain - have
    if len(missing) == 1:
        return (f"Figs. 4-9 drawn without a {missing.pop()} run with uncertainties",)
    return ()


class LogDamageError(ValueError):
    """A run folder's log has damaged records and the caller did not allow it."""


def write_report(
    run_dirs: Sequence[Path | str], out_dir: Path | str, allow_damage: bool = False
) -> ReportResult:
    """Write figures, the metrics table and one Rerun recording per run folder.

    Parameters
    ----------
    run_dirs : sequence of Path or str
        SITL run folders (each with ``run.json``, ``plant_link.tlog`` and ``flight.tlog``).
    out_dir : Path or str
        Report folder (created if missing); see the module docstring for its layout.
    allow_damage : bool
        Report from logs with damaged records (skipped and counted by the reader) instead
        of raising :class:`LogDamageError`.

    Returns
    -------
    ReportResult
        The files written and the figures left out for want of a run.

    Raises
    ------
    FileNotFoundError
        If a run folder lacks ``run.json`` or a log.
    ValueError
        If a ``run.json`` names an unknown controller or the logs share no control step.
    LogDamageError
        If a log has damaged records and ``allow_damage`` is False (nothing is written).
    """
    out = Path(out_dir)
    runs = _describe([Path(d) for d in run_dirs])
    series = {run.name: load_flight_series(run.run_dir) for run in runs}
    damaged = [rep for s in series.values() for rep in s.reports if rep.damaged]
    if damaged and not allow_damage:
        raise LogDamageError(
            "damaged log records in "
            + "; ".join(f"{rep.path} ({rep.summary()})" for rep in damaged)
            + " (--allow-damage reports from what could be read)"
        )
    out.mkdir(parents=True, exist_ok=True)
    labelled = [figures.LabelledRun(series[r.name], r.label, r.role) for r in runs]
    figs = figures.paper_figures(labelled)
    if labelled:
        figs[figures.SPECTRUM_KEY] = figures.command_spectrum_figure(labelled)
    pngs = figures.save_figures(figs, out / "figures")
    table = tables.metrics_table([(series[r.name], r.name, r.role) for r in runs])
    table_json, table_md = tables.write_table(table, out)
    recordings = {}
    for run in runs:
        positions = rerun_log.read_positions_ned_m(run.run_dir, series[run.name].time_s)
        recordings[run.name] = rerun_log.write_rrd(
            series[run.name],
            out / "recordings" / f"{run.name}.rrd",
            recording_name(run.name, run.role),
            positions,
        )
    if len(runs) > 1:  # the runs in one recording, overlaid and side by side
        recordings[COMPARE_RECORDING] = rerun_log.write_compare_rrd(
            [(run.name, run.label, series[run.name]) for run in runs],
            out / "recordings" / f"{COMPARE_RECORDING}.rrd",
            "compare: " + ", ".join(run.name for run in runs),
        )
    return ReportResult(
        runs=tuple(runs),
        figures=pngs,
        skipped_figures=figures.skipped_figures(labelled),
        notes=_notes(runs),
        table_json=table_json,
        table_md=table_md,
        recordings=recordings,
    )
