"""The campaign's Parquet table, written incrementally and read back for ``--resume``.

Rows are written as they arrive, in small part files (``parts/part-NNNNNN.parquet``, each
written to a temporary name and renamed, so a killed campaign leaves only whole parts);
reading takes every part and keeps the first row of each row id (a run retried after a
worker died is counted once). :meth:`ResultStore.finish` writes the whole table, sorted by
row id, to ``results.parquet``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from gcs_tools.campaign.flight import METRIC_COLUMNS

RESULTS = "results.parquet"
PARTS = "parts"
PARAM_PREFIX = "param:"

#: The fixed columns of every row.
BASE_FIELDS = (
    ("row", pa.int64()),
    ("sample_index", pa.int64()),
    ("phase", pa.string()),
    ("candidate", pa.int64()),
    ("controller", pa.string()),
    ("feedback", pa.string()),
    ("scenario", pa.string()),
    ("seed", pa.int64()),
    ("version", pa.string()),
    ("status", pa.string()),  # "pass", "fail", "diverged" or "error"
    ("passed", pa.bool_()),
    ("diverged", pa.bool_()),
    ("divergence_s", pa.float64()),
    ("error", pa.string()),
    ("broken", pa.string()),  # the pass criteria a run broke
    ("objective", pa.float64()),
    ("wall_s", pa.float64()),
    ("worker", pa.string()),
    ("estimator_rejections", pa.string()),
    ("sample_json", pa.string()),
)


def schema(parameters: Sequence[str]) -> pa.Schema:
    """The table's schema: base fields, one float column per parameter, the metrics."""
    fields = [pa.field(n, t) for n, t in BASE_FIELDS]
    fields += [pa.field(PARAM_PREFIX + p, pa.float64()) for p in parameters]
    fields += [pa.field(m, pa.float64()) for m in METRIC_COLUMNS]
    return pa.schema(fields)


def read_rows(folder: Path) -> dict[int, dict[str, Any]]:
    """Every row of a campaign folder by row id (first of duplicates kept)."""
    files = []
    if (folder / RESULTS).is_file():
        files.append(folder / RESULTS)
    files += sorted((folder / PARTS).glob("part-*.parquet")) if (folder / PARTS).is_dir() else []
    rows: dict[int, dict[str, Any]] = {}
    for file in files:  # a part is written to .tmp and renamed: a .parquet is whole
        for record in pq.read_table(file).to_pylist():
            rows.setdefault(int(record["row"]), record)
    return rows


class ResultStore:
    """Rows of one campaign folder: the finished ones, and a writer of new ones."""

    def __init__(
        self, folder: Path, parameters: Sequence[str], flush_every: int = 16, flush_s: float = 1.0
    ) -> None:
        self.folder, self.schema = folder, schema(parameters)
        (folder / PARTS).mkdir(parents=True, exist_ok=True)
        self.rows = read_rows(folder)
        self._pending: list[dict[str, Any]] = []
        self._flush_every, self._flush_s = flush_every, flush_s
        self._flushed = time.monotonic()
        existing = sorted((folder / PARTS).glob("part-*.parquet"))
        self._next_part = int(existing[-1].stem.split("-")[1]) + 1 if existing else 0

    def has(self, row: int) -> bool:
        """Whether a row is already in the table (finished, maybe as an error row)."""
        return row in self.rows

    def add(self, records: Iterable[dict[str, Any]]) -> int:
        """Add rows (duplicates of a known row id are dropped); the number added."""
        added = 0
        for record in records:
            row = int(record["row"])
            if row in self.rows:
                continue
            self.rows[row] = record
            self._pending.append(record)
            added += 1
        late = time.monotonic() - self._flushed >= self._flush_s
        if len(self._pending) >= self._flush_every or (self._pending and late):
            self.flush()
        return added

    def flush(self) -> None:
        """Write the pending rows as one part file (atomically)."""
        if not self._pending:
            return
        table = pa.Table.from_pylist(self._pending, schema=self.schema)
        final = self.folder / PARTS / f"part-{self._next_part:06d}.parquet"
        tmp = final.with_suffix(".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        self._next_part += 1
        self._pending = []
        self._flushed = time.monotonic()

    def finish(self) -> Path:
        """Write every row, sorted by row id, to ``results.parquet``; its path."""
        self.flush()
        records = [self.rows[k] for k in sorted(self.rows)]
        table = pa.Table.from_pylist(records, schema=self.schema)
        final = self.folder / RESULTS
        tmp = final.with_suffix(".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        return final
