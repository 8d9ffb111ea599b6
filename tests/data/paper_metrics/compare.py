"""Compare two folders of paper-metric JSON files to the last digit, ignoring wall time.

    python tests/data/paper_metrics/compare.py tests/data/paper_metrics/before DIR

``record.sh DIR`` writes such a folder from the current code. Exit 0 if every number
outside the wall-clock keys is identical, 1 otherwise (each difference printed); keys the
second folder has and the first has not (metrics added since) are counted, not compared.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

WALL_KEYS = {"wall_s", "realtime_factor", "wall_per_sim"}
#: Labels renamed on purpose since the "before" files were recorded: the baseline controller
#: was "backstepping" in the offline metrics and is "baseline" everywhere now.
RENAMED = {"backstepping": "baseline"}


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in WALL_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return RENAMED.get(value, value) if isinstance(value, str) else value


def _differences(a, b, path=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key not in a:
                ADDED.append(f"{path}.{key}")  # a metric the first folder did not have yet
                continue
            yield from _differences(a.get(key), b.get(key), f"{path}.{key}")
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            yield from _differences(x, y, f"{path}[{i}]")
    elif a != b:
        yield f"{path}: {a!r} != {b!r}"


ADDED: list[str] = []


def main(before: str, after: str) -> int:
    bad = 0
    for file in sorted(Path(before).glob("*.json")):
        other = Path(after) / file.name
        if not other.exists():
            print(f"{other}: missing")
            bad += 1
            continue
        diffs = list(
            _differences(
                _strip(json.loads(file.read_text())), _strip(json.loads(other.read_text()))
            )
        )
        for d in diffs:
            print(f"{file.name}{d}")
        bad += len(diffs)
        added = f" ({len(ADDED)} keys added)" if ADDED else ""
        ADDED.clear()
        print(f"{file.name}: {'identical' if not diffs else f'{len(diffs)} differences'}{added}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
