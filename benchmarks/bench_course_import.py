"""Course import time per Tour de France route, against a bare read of the same file.

The baseline is what no import can avoid: `json.load` of the GeoJSON and one vectorised
`Geod.inv` over its raw points (the geodesic length). The ratio says how much the repairs,
the elevation cleaning, the resampling and the headings add on top. The 40.7 km
Lacapelle-Marival-Rocamadour route is printed first.

Run: .venv/bin/python benchmarks/bench_course_import.py [repeats]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from pyproj import Geod

from pacinglab.io.courses import read_course

from timing import best_of

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
FIRST = "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour.geojson"
GEOD = Geod(ellps="WGS84")


def bare_read(path: Path) -> float:
    """Geodesic length (m) of the raw points: json.load plus one Geod.inv."""
    with path.open() as stream:
        document = json.load(stream)
    lines = [
        np.asarray(part, dtype=float)
        for feature in document["features"]
        for part in feature["geometry"]["coordinates"]
    ]
    points = np.concatenate(lines)
    _, _, step_m = GEOD.inv(points[:-1, 0], points[:-1, 1], points[1:, 0], points[1:, 1])
    return float(np.sum(step_m))


def main() -> int:
    """Print one line per course: points, import time, baseline time and their ratio."""
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    folder = SHARED_DATA / "courses"
    if not folder.is_dir():
        print(f"skipped: real data folder {folder} is absent")
        return 0
    paths = sorted(folder.glob("*.geojson"), key=lambda path: (path.name != FIRST, path.name))
    print(f"{'course':58} {'points':>7} {'import_ms':>10} {'bare_ms':>8} {'ratio':>6}")
    for path in paths:
        course = read_course(path)
        import_s = best_of(repeats, lambda path=path: read_course(path))
        bare_s = best_of(repeats, lambda path=path: bare_read(path))
        print(
            f"{path.stem:58} {course.points:>7} {import_s * 1e3:>10.1f} {bare_s * 1e3:>8.1f} "
            f"{import_s / bare_s:>6.1f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
