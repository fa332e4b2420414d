"""What a course may be: at most 1,000 km long, 500,000 points and 10 km between points.

Before these bounds, the elevation cleaning's 1 m grid made a point per metre of whatever
length a file gave: a 44-byte CSV of two points 10⁶ km apart asked `np.linspace` for 10⁹
points (8 GB, and the server grew to 15 GB without answering), and a 10,000 km one was
accepted at 1.15 GB. Each bound is refused before any grid is made, naming the limit; a
course at the limits is read in a bounded memory; and the four Tour de France time trials
are cleaned and solved exactly as before the bounds (the grid is unchanged).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pacinglab.athlete_profile import AthleteProfile
from pacinglab.errors import InputError
from pacinglab.io.courses import read_course, read_course_bytes
from pacinglab.physics.course import (
    MAX_COURSE_LENGTH_M,
    MAX_COURSE_POINTS,
    MAX_POINT_GAP_M,
    course_from_track,
)
from pacinglab.seed import SUBJECT_14_PROFILE
from pacinglab.solver.request import SolveRequest

HUGE_CSV = b"distance_m,elevation_m\n0,0\n1000000000,0\n"
"""The 44-byte course of the hostile-input probe: two points 1,000,000 km apart."""


def _csv(distance_m: np.ndarray, elevation_m: np.ndarray) -> bytes:
    rows = "\n".join(f"{d:.3f},{h:.2f}" for d, h in zip(distance_m, elevation_m, strict=True))
    return f"distance_m,elevation_m\n{rows}\n".encode()


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (HUGE_CSV, "is 1,000,000 km long; a course may be at most 1,000 km"),
        (
            b"distance_m,elevation_m\n0,0\n10000000,0\n",
            "is 10,000 km long; a course may be at most 1,000 km",
        ),
        (
            b"distance_m,elevation_m\n0,0\n1000001,0\n",
            "is 1,000 km long; a course may be at most 1,000 km",
        ),
        (b"distance_m,elevation_m\n0,0\n1e300,0\n", "a course may be at most 1,000 km"),
        (
            b"distance_m,elevation_m\n0,0\n5000,10\n20000.5,0\n",
            "has 15.0 km between two points (from km 5.0); a course may have at most 10 km",
        ),
    ],
)
def test_a_course_past_a_bound_is_refused_naming_it(data: bytes, words: str) -> None:
    with pytest.raises(InputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        read_course_bytes(data, "course.csv")


def test_too_many_points_are_refused_before_the_track_is_measured() -> None:
    count = MAX_COURSE_POINTS + 1
    with pytest.raises(InputError, match=r"has 500,001 points; a course may have at most 500,000"):
        course_from_track(
            elevation_m=np.zeros(count), distance_m=np.arange(count, dtype=float), source="big"
        )


def test_a_course_at_every_bound_is_a_course() -> None:
    """1,000 km in 500,000 points, with one step of exactly 10 km: accepted, and cleaned onto
    the 25 m grid (40,001 points), its length kept."""
    distance_m = np.linspace(0.0, MAX_COURSE_LENGTH_M - MAX_POINT_GAP_M, MAX_COURSE_POINTS - 1)
    distance_m = np.append(distance_m, MAX_COURSE_LENGTH_M)
    elevation_m = 100.0 * np.sin(distance_m / 5_000.0)
    course = course_from_track(elevation_m=elevation_m, distance_m=distance_m, source="edge")
    assert course.length_m == MAX_COURSE_LENGTH_M
    assert course.points == 40_001


def _peak_memory_mb(code: str) -> float:
    """VmHWM of a fresh interpreter that imports the reader and runs `code`, MB."""
    script = (
        "from pacinglab.io.courses import read_course_bytes\n"
        "from pacinglab.errors import InputError\n"
        f"{code}\n"
        "print(next(l for l in open('/proc/self/status') if l.startswith('VmHWM')).split()[1])"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    return int(done.stdout.split()[-1]) / 1024


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
def test_the_44_byte_course_is_refused_in_the_memory_of_an_idle_reader() -> None:
    """The refusal costs nothing beyond the imports (within 50 MB of reading nothing); the
    course at every bound above stays within 500 MB of it."""
    idle_mb = _peak_memory_mb("pass")
    refused_mb = _peak_memory_mb(
        f"try:\n    read_course_bytes({HUGE_CSV!r}, 'c.csv')\nexcept InputError:\n    pass"
    )
    edge_mb = _peak_memory_mb(
        "import numpy as np\n"
        "from pacinglab.physics.course import course_from_track\n"
        "d = np.append(np.linspace(0.0, 990000.0, 499999), 1000000.0)\n"
        "course_from_track(elevation_m=np.sin(d / 5000.0), distance_m=d, source='edge')"
    )
    assert refused_mb - idle_mb < 50.0, (idle_mb, refused_mb)
    assert edge_mb - idle_mb < 500.0, (idle_mb, edge_mb)


TOUR_COURSES = {
    # file: (cleaned climbing m, optimal finish s of Table II subject 14, every default),
    # as the cleaning and the solver gave them before the course bounds
    "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour.geojson": (413.15613862938574, 4307.6425),
    "tdf2023_stage16_ITT_Passy_Combloux.geojson": (624.8934966659608, 3356.0548),
    "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson": (
        279.84231998361065,
        2763.9241,
    ),
    "tdf2024_stage21_ITT_Monaco_Nice.geojson": (713.0698237629567, 4572.9082),
}


@pytest.mark.parametrize("filename", sorted(TOUR_COURSES))
def test_the_tour_courses_climb_and_solve_as_before(shared_data: Path, filename: str) -> None:
    """Same grid, same numbers: climbing to 1e-9 relative (the same arithmetic), the finish to
    0.05 s (the solver's floating-point sums may differ in the last bits across builds)."""
    climbing_m, finish_s = TOUR_COURSES[filename]
    course = read_course(shared_data / "courses" / filename)
    assert course.climbing_m == pytest.approx(climbing_m, rel=1e-9)
    profile = AthleteProfile(**SUBJECT_14_PROFILE)
    solution = SolveRequest.from_options(course, profile, {}).solve()
    assert solution.total_time_s == pytest.approx(finish_s, abs=0.05)


def test_the_bounds_are_in_the_api_documentation() -> None:
    text = (Path(__file__).parents[1] / "docs" / "api.md").read_text()
    for words in ("1,000 km", "500,000 points", "10 km between points"):
        assert words in text, words
