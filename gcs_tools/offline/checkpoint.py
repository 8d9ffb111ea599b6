"""Checkpoints of an in-process flight: its whole state at a frame, saved and flown on from.

A checkpoint holds every record the compiled loop changes (the plant with its sensors'
state and its block of noise, the plant's codec record, the flight computer's link,
memory, schedule, frame and step records), the plant's noise generator (numpy's
``bit_generator.state``), the rows recorded so far, the frame it was taken before, and
the gains flown. What does not change in flight (the model, the codec tables) is not
saved but fingerprinted: a checkpoint only restores into a run of the same aircraft,
codec and frame period, else :class:`CheckpointError` names what differs.

Flown on with the same configuration, a restored run is the original bit for bit (every
record and every row after it). Flown on with other gains (``f16-sitl offline --from FILE
--set KEY=VALUE``), the law in force from that frame is the new one, and the observers are
retuned from the old gains to the new ones as the flight computer retunes them on a
``PARAM_SET`` (``autopilot.flight.step.retune_memory``): a fork of the flight at that
moment. Files are ``numpy.savez`` archives read with ``allow_pickle=False``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from autopilot.flight.step import retune_memory
from gcs_tools.offline import loop

FORMAT = 1  #: the checkpoint layout's version
#: the records a frame changes, by name: (run field, flight field or None)
STATE = {
    "plant": ("plant", None),
    "plant_io": ("plant_io", None),
    "link": ("link", None),
    "memory": ("flight", "memory"),
    "schedule": ("flight", "schedule"),
    "frame": ("flight", "frame"),
    "step": ("flight", "step"),
}


class CheckpointError(ValueError):
    """A checkpoint that cannot be restored here; the message names the file and why."""


def _record(run: loop.Run, name: str) -> np.ndarray:
    field, sub = STATE[name]
    value = getattr(run, field)
    return getattr(value, sub) if sub is not None else value


def fingerprint(run: loop.Run) -> str:
    """A digest of what a checkpoint does not save: the model, the codec tables, the period."""
    h = hashlib.sha256()
    for part in (run.model, run.plant_table, run.fc_table):
        h.update(np.ascontiguousarray(part).view(np.uint8).tobytes())
    h.update(repr((run.feedback, run.wire, run.dt_s)).encode())
    return h.hexdigest()


def save_checkpoint(
    path: Path,
    run: loop.Run,
    rec: loop.Records,
    k: int,
    rng: np.random.Generator | None,
    gains: np.ndarray,
) -> Path:
    """Write the run's state before frame ``k`` to ``path`` (a ``.npz``); the path."""
    meta = {
        "format": FORMAT,
        "frame": int(k),
        "time_s": k * run.dt_s,
        "fingerprint": fingerprint(run),
        "rng": None if rng is None else rng.bit_generator.state,
    }
    arrays: dict[str, Any] = {f"state_{n}": np.asarray(_record(run, n)) for n in STATE}
    arrays |= {
        f"rec_{n}": np.asarray(r[:k]) for n, r in zip(loop.Records._fields, rec, strict=True)
    }
    np.savez(path, meta=np.array(json.dumps(meta)), gains=np.asarray(gains), **arrays)
    return path


def restore_checkpoint(
    path: Path,
    run: loop.Run,
    rec: loop.Records,
    rng: np.random.Generator | None,
    gains: np.ndarray,
) -> int:
    """Put a checkpoint's state into ``run`` (in place); the frame to fly on from.

    Raises
    ------
    CheckpointError
        If the file is not a checkpoint, or was taken of another aircraft, codec, period,
        feedback, or of a longer flight than ``rec`` holds.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            saved = {k: data[k] for k in data.files}
    except (OSError, ValueError, KeyError) as exc:
        raise CheckpointError(f"{path}: not a checkpoint ({exc})") from None
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')}, not {FORMAT}")
    if meta["fingerprint"] != fingerprint(run):
        raise CheckpointError(
            f"{path}: taken of another aircraft, codec, frame period or feedback than this run "
            "(the scenario's trim and loading, the plant and sensor configs, --estimator)"
        )
    k = int(meta["frame"])
    if k > len(rec.truth):
        raise CheckpointError(f"{path}: taken at frame {k}, after this flight's end")
    if (meta["rng"] is None) != (rng is None):
        raise CheckpointError(f"{path}: taken with other feedback (noise generator or none)")
    for name in STATE:
        np.copyto(_record(run, name), saved[f"state_{name}"])
    for field, rows in zip(loop.Records._fields, rec, strict=True):
        rows[:k] = saved[f"rec_{field}"]
    if rng is not None:
        rng.bit_generator.state = meta["rng"]
    old = saved["gains"]
    if old.shape != np.shape(gains) or not np.array_equal(old, gains):
        if run.flight.memory[0].engaged:
            retune_memory(run.flight.memory, old, np.asarray(gains))
    return k
