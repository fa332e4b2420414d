"""Read time per real activity file, against a bare parse of the same file in the same run.

The baseline is what no reader can avoid: iterating every fitdecode frame (same CRC check) for
FIT, a defusedxml parse plus a walk over all elements for XML, `csv.reader` over the text for
CSV. The ratio says how much our conversion, checks and repairs add on top.

Run: .venv/bin/python benchmarks/bench_readers.py [repeats]
"""

from __future__ import annotations

import csv
import io
import sys
from pathlib import Path

import defusedxml.ElementTree
import fitdecode

from pacinglab.io import read_activity

from timing import best_of

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def bare_parse(path: Path) -> int:
    """Frames, elements or rows in the file, parsed without any conversion."""
    data = path.read_bytes()
    suffix = path.suffix.lower()
    if suffix == ".fit":
        with fitdecode.FitReader(
            io.BytesIO(data),
            check_crc=fitdecode.CrcCheck.RAISE,
            error_handling=fitdecode.ErrorHandling.IGNORE,
        ) as reader:
            return sum(1 for _ in reader)
    if suffix in (".gpx", ".tcx"):
        return sum(1 for _ in defusedxml.ElementTree.fromstring(data).iter())
    return sum(1 for _ in csv.reader(io.StringIO(data.decode("utf-8-sig"))))


def main() -> int:
    """Print one line per file: records, reader time, baseline time and their ratio."""
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    if not SHARED_DATA.is_dir():
        print(f"skipped: real data folder {SHARED_DATA} is absent")
        return 0
    paths = sorted((SHARED_DATA / "rides").iterdir()) + sorted((SHARED_DATA / "tests").iterdir())
    print(f"{'file':56} {'records':>8} {'read_s':>8} {'bare_s':>8} {'ratio':>6}")
    for path in paths:
        records = read_activity(path).time_s.size
        read_s = best_of(repeats, lambda path=path: read_activity(path))
        bare_s = best_of(repeats, lambda path=path: bare_parse(path))
        print(f"{path.name:56} {records:8d} {read_s:8.3f} {bare_s:8.3f} {read_s / bare_s:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
