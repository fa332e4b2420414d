"""Course import on the real files of the shared data folder (skipped when it is absent).

Official figures are those of the MANIFEST (the Tour de France stage pages): length to 0.1 km,
climbing rounded. The targets: length within 1 % (the geodesic sum of a route drawn at about
10 m spacing), cleaned climbing within 10 %, and grades within the ±25 % a road allows.
"""

from __future__ import annotations

import numpy as np
import pytest

from pacinglab.io.courses import read_course, write_course

COURSES = {
    "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson": (25_200.0, 272.0),
    "tdf2023_stage16_ITT_Passy_Combloux.geojson": (22_400.0, 630.0),
    "tdf2022_stage20_ITT_Lacapelle-Marival_Rocamadour.geojson": (40_700.0, 415.0),
    "tdf2024_stage21_ITT_Monaco_Nice.geojson": (35_200.0, 714.0),
}


@pytest.mark.parametrize("filename", sorted(COURSES))
def test_tour_de_france_courses_meet_the_official_figures(shared_data, filename):
    length_m, climbing_m = COURSES[filename]
    course = read_course(shared_data / "courses" / filename)
    assert course.length_m == pytest.approx(length_m, rel=0.01)
    assert course.climbing_m == pytest.approx(climbing_m, rel=0.10)
    assert course.max_grade <= 0.25 and course.min_grade >= -0.25
    assert course.heading_deg is not None and course.latitude_deg is not None
    # whole-metre elevations at ~10 m: the raw profile climbs at least as much as the clean one
    assert course.raw_climbing_m >= course.climbing_m


def steepest_average_grade(distance_m: np.ndarray, elevation_m: np.ndarray, span_m: float) -> float:
    """The largest mean grade over any `span_m` of the course (grid points as window ends)."""
    steps = round(span_m / (distance_m[1] - distance_m[0]))
    rise_m = elevation_m[steps:] - elevation_m[:-steps]
    return float((rise_m / (distance_m[steps:] - distance_m[:-steps])).max())


def test_cote_de_domancy_keeps_its_grade(shared_data):
    # The Côte de Domancy on Passy-Combloux is officially 2.5 km at 9.4 %: the cleaned profile
    # keeps its steepest 2.5 km within half a point of that, and its steepest 25 m section
    # between the climb's mean and the 25 % limit (the road has ramps of about 15 %).
    course = read_course(shared_data / "courses" / "tdf2023_stage16_ITT_Passy_Combloux.geojson")
    assert steepest_average_grade(course.distance_m, course.elevation_m, 2500.0) == pytest.approx(
        0.094, abs=0.005
    )
    assert 0.094 < course.max_grade < 0.2


def test_export_and_import_keep_length_and_climbing(shared_data, tmp_path):
    # A second import smooths the cleaned profile again (σ √2 in all): only crests and dips
    # lose height, so the climbing stays within 2 %. GPX and GeoJSON carry the imported track
    # and CSV its own distances, so the length survives to the 1e-7° rounding of the positions
    # (1 cm per point): 1e-4 relative. Passy–Combloux has the hairpins: chords between evenly
    # spaced points would shorten it by 1 %.
    for name in (
        "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin",
        "tdf2023_stage16_ITT_Passy_Combloux",
    ):
        course = read_course(shared_data / "courses" / f"{name}.geojson")
        for format in ("gpx", "geojson", "csv"):
            path = tmp_path / f"course.{format}"
            write_course(course, path, format)
            again = read_course(path)
            assert again.length_m == pytest.approx(course.length_m, rel=1e-4), format
            assert again.climbing_m == pytest.approx(course.climbing_m, rel=0.02), format


def test_recorded_ride_is_a_course(shared_data):
    # sweatpy-ardennes: 57.6 km and about 1,290 m of climbing per the MANIFEST (the device's
    # summary). The positions give the length within 1 % (the device's own distance channel
    # ends at 57.57 km); the barometric altitude in 0.2 m steps cleans to within 5 % of the
    # climbing.
    course = read_course(shared_data / "rides" / "sweatpy-ardennes-4078723797.fit")
    assert course.length_m == pytest.approx(57_600.0, rel=0.01)
    assert course.climbing_m == pytest.approx(1_290.0, rel=0.05)
    assert course.max_grade <= 0.25 and course.min_grade >= -0.25
