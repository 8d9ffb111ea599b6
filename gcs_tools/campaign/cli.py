"""``f16-sitl campaign`` and ``--from-campaign``: the campaign folder and its rows.

A campaign folder holds ``campaign.toml`` (the spec as given), ``campaign.json`` (version,
state, summary of the search), ``parts/`` (rows as they arrive) and ``results.parquet``
(every row, by row id, when the campaign ends).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from gcs_tools.campaign.runner import (
    Engine,
    Progress,
    open_client,
    software_version,
    warm_up_samples,
)
from gcs_tools.campaign.search import RUNNERS
from gcs_tools.campaign.spec import CampaignSpec, load_spec
from gcs_tools.campaign.store import ResultStore, read_rows

SPEC_FILE = "campaign.toml"
META_FILE = "campaign.json"


def parameters(spec: CampaignSpec) -> list[str]:
    """Every parameter a row of this campaign can carry, in column order."""
    names = [d.name for d in spec.dimensions] + list(spec.fixed)
    if spec.tuning is not None:
        names += [g.name for g in spec.tuning.gains if g.name not in names]
    return names


def is_campaign(folder: Path) -> bool:
    """Whether a folder is a campaign folder."""
    return (folder / SPEC_FILE).is_file() and (folder / META_FILE).is_file()


def load_row(folder: str | Path, row: int) -> dict[str, Any]:
    """The stored row ``row`` of a campaign folder (its ``sample_json`` re-flies it)."""
    folder = Path(folder)
    if not is_campaign(folder):
        raise ValueError(f"{folder}: not a campaign folder (no {SPEC_FILE} and {META_FILE})")
    rows = read_rows(folder)
    if row not in rows:
        raise ValueError(f"{folder}: no row {row} (rows 0..{max(rows, default=-1)})")
    return rows[row]


def _prepare_folder(spec: CampaignSpec, out: Path, resume: bool) -> None:
    if out.exists() and any(out.iterdir()):
        if not resume:
            raise ValueError(
                f"--out {out}: exists and is not empty (--resume completes the campaign in it)"
            )
        if not is_campaign(out):
            raise ValueError(f"--resume {out}: not a campaign folder")
        if (out / SPEC_FILE).read_text() != spec.text:
            raise ValueError(f"--resume {out}: its {SPEC_FILE} differs from {spec.source}")
        return
    out.mkdir(parents=True, exist_ok=True)
    (out / SPEC_FILE).write_text(spec.text)


def run_campaign(
    spec_path: str,
    out: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    batch: int | None = None,
    quiet: bool = False,
) -> dict[str, Any]:
    """Run (or complete) a campaign; its summary, also written to ``campaign.json``.

    Parameters
    ----------
    spec_path : str
        The campaign spec.
    out : str, optional
        Campaign folder (default ``runs/campaign-<name>-<time>``).
    workers : int, optional
        Workers of the embedded cluster (default one per core).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler.
    resume : bool
        Complete the campaign in ``out`` without flying its finished rows again.
    batch : int, optional
        Runs per task (default: about four tasks per worker, at most 16 runs each).
    quiet : bool
        No progress line.

    Returns
    -------
    dict
        The summary.
    """
    spec = load_spec(spec_path)
    folder = (
        Path(out)
        if out
        else Path("runs") / f"campaign-{spec.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    )
    _prepare_folder(spec, folder, resume)
    from gcs_tools.campaign.flight import check_sample
    from gcs_tools.campaign.sampling import base_sample

    for c in spec.controllers:  # a bad key fails here, before any worker starts
        check_sample(base_sample(spec, c))
    version = software_version()
    meta_path = folder / META_FILE
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
    meta.update(
        name=spec.name, kind=spec.kind, spec=str(spec.source), version=version, state="running"
    )
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    store = ResultStore(folder, parameters(spec))
    progress = Progress(0, None if quiet else sys.stderr)
    t0 = time.perf_counter()
    with open_client(workers, scheduler, warm_up_samples(spec)) as client:
        engine = Engine(client, spec, store, version, progress, batch)
        summary = RUNNERS[spec.kind](engine, spec)
    progress.close()
    store.finish()
    rows = store.rows.values()
    summary.update(
        rows=len(store.rows),
        passed=sum(bool(r["passed"]) for r in rows),
        errors=sum(r["status"] == "error" for r in rows),
        diverged=sum(bool(r["diverged"]) for r in rows),
        wall_s=time.perf_counter() - t0,
    )
    meta.update(state="done", summary=summary)
    meta_path.write_text(json.dumps(meta, indent=1) + "\n")
    if not quiet:
        print(f"campaign folder: {folder}", file=sys.stderr)
    return summary
