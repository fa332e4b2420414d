"""The files the readers' fuzzers damage (tests/test_fuzz_readers.py, benchmarks/fuzz_readers.py):
one small generated file of each format, and the smallest real file of each kind."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from support.writers import write_csv, write_fit, write_geojson, write_gpx, write_tcx


def generated_files(folder: Path) -> dict[str, bytes]:
    """One small file of each format, made by the tests' writers."""
    time_s = np.arange(0.0, 120.0)
    power_w = 200.0 + 50.0 * np.sin(time_s / 10.0)
    lat = 45.0 + 1e-4 * time_s
    lon = 5.0 + 1e-4 * time_s
    ele = 100.0 + 0.1 * time_s
    distance = 10.0 * time_s
    channels = {"latitude_deg": lat, "longitude_deg": lon, "altitude_m": ele}
    line = [[float(x), float(y), float(z)] for x, y, z in zip(lon, lat, ele, strict=True)]
    return {
        "ride.fit": write_fit(folder / "r.fit", time_s, power_w, **channels).read_bytes(),
        "ride.tcx": write_tcx(folder / "r.tcx", time_s, power_w, **channels).read_bytes(),
        "ride.gpx": write_gpx(folder / "r.gpx", time_s, power_w, **channels).read_bytes(),
        "ride.csv": write_csv(
            folder / "r.csv", time_s, power_w, distance_m=distance, altitude_m=ele
        ).read_bytes(),
        "route.geojson": write_geojson(folder / "r.geojson", [line[:60], line[60:]]).read_bytes(),
        "route.json": json.dumps({"type": "LineString", "coordinates": line}).encode(),
    }


REAL_FILES = [
    "rides/null_compressed_speed_dist.fit",
    "tests/peripedal-step-test.csv",
    "tests/bsx-ramp-test-fitcsv.csv",
    "courses/tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson",
]
"""The smallest real file of each kind, below the shared data folder (`SHARED_DATA`)."""
