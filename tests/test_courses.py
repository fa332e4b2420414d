"""Course import on synthetic files with known answers: geodesic length, a noisy climb, every
format, repairs, refusals, export and the summary."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from pacinglab.errors import InputError
from pacinglab.io.courses import read_course, read_course_bytes, write_course
from pacinglab.physics.course import Course, course_from_track, course_summary
from pacinglab.physics.elevation import clean_elevation, climbing_m, given_points_grid_m

from support.writers import (
    write_course_csv,
    write_fit,
    write_fit_course,
    write_geojson,
    write_gpx,
    write_tcx,
)

WGS84_A_M = 6378137.0
WGS84_F = 1 / 298.257223563
WGS84_E2 = WGS84_F * (2 - WGS84_F)
START_LATITUDE_DEG = 45.0
LONGITUDE_DEG = 6.0
STEP_M = 10.0


def meridian_arc_m(latitude_from_deg: float, latitude_to_deg: float) -> float:
    """Meridian arc length on the WGS84 ellipsoid, ∫ M(φ) dφ with the meridional radius of
    curvature M(φ) = a (1 − e²) / (1 − e² sin² φ)^(3/2), integrated by quadrature."""

    def radius_m(phi: float) -> float:
        return WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * math.sin(phi) ** 2) ** 1.5

    arc_m, _ = quad(radius_m, math.radians(latitude_from_deg), math.radians(latitude_to_deg))
    return arc_m


def latitude_after_m(distance_m: np.ndarray) -> np.ndarray:
    """Latitudes north of START_LATITUDE_DEG at `distance_m` along the meridian, from the local
    meridional radius (the error over 7 km is under 1 mm of arc per point, checked below)."""
    phi = math.radians(START_LATITUDE_DEG)
    radius_m = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * math.sin(phi) ** 2) ** 1.5
    return START_LATITUDE_DEG + np.degrees(np.asarray(distance_m) / radius_m)


def ramp_profile_m(distance_m: np.ndarray) -> np.ndarray:
    """1 km flat at 500 m, 5 km at 6 % (300 m of climbing), 1 km flat at 800 m."""
    return 500.0 + 0.06 * np.clip(np.asarray(distance_m) - 1000.0, 0.0, 5000.0)


@pytest.fixture
def ramp() -> dict[str, np.ndarray]:
    """The ramp course along the meridian at 6° E, a point every 10 m, exact elevations."""
    distance_m = np.arange(0.0, 7000.0 + STEP_M / 2, STEP_M)
    latitude_deg = latitude_after_m(distance_m)
    return {
        "latitude_deg": latitude_deg,
        "longitude_deg": np.full(distance_m.size, LONGITUDE_DEG),
        "altitude_m": ramp_profile_m(distance_m),
        "time_s": distance_m / 10.0,
    }


def expected_length_m(ramp: dict[str, np.ndarray]) -> float:
    return meridian_arc_m(START_LATITUDE_DEG, float(ramp["latitude_deg"][-1]))


def test_length_on_a_meridian_is_the_ellipsoid_arc(ramp):
    # Along a meridian the geodesic is the meridian itself, so the sum of the geodesic steps
    # equals the meridian arc of the ellipsoid formula (quadrature good to well under 1 mm);
    # the heading is due north, 0°.
    course = course_from_track(
        elevation_m=ramp["altitude_m"],
        latitude_deg=ramp["latitude_deg"],
        longitude_deg=ramp["longitude_deg"],
    )
    assert course.length_m == pytest.approx(expected_length_m(ramp), abs=1e-3)
    assert course.length_m == pytest.approx(7000.0, abs=0.5)  # the local-radius construction
    assert np.allclose(course.heading_deg, 0.0, atol=1e-6)
    assert course.latitude_deg[-1] == pytest.approx(ramp["latitude_deg"][-1], abs=1e-9)


def test_length_along_the_equator_is_a_times_the_longitude_span():
    # On the equator the geodesic (for spans under (1 − f) π) is the equator: length a Δλ.
    longitude_deg = np.linspace(10.0, 10.05, 201)
    course = course_from_track(
        elevation_m=np.zeros(longitude_deg.size),
        latitude_deg=np.zeros(longitude_deg.size),
        longitude_deg=longitude_deg,
    )
    assert course.length_m == pytest.approx(WGS84_A_M * math.radians(0.05), abs=1e-3)
    assert np.allclose(course.heading_deg, 90.0, atol=1e-6)  # due east


def test_noisy_whole_metre_climb_is_cleaned(ramp):
    # The ramp with GPS-like noise (σ = 1 m per point) rounded to whole metres, as official route
    # files are. The climb is 5 km × 6 % = 300 m; smoothing keeps a monotone ramp's height, so
    # what is left over comes from the noise: within 3 %. The grade at mid-climb is 6 %, and
    # the steepest section stays within 1 point of it. Raw point-to-point steps of ±1-3 m on
    # 10 m add, on each of the 700 steps, the mean positive part of a step of σ √2 = 1.4 m
    # (about 0.56 m on the flats): the raw climbing is well over 1.5 times the real one.
    rng = np.random.default_rng(7)
    noisy_m = np.round(ramp["altitude_m"] + rng.normal(0.0, 1.0, ramp["altitude_m"].size))
    course = course_from_track(
        elevation_m=noisy_m, latitude_deg=ramp["latitude_deg"], longitude_deg=ramp["longitude_deg"]
    )
    assert course.climbing_m == pytest.approx(300.0, rel=0.03)
    assert 0.055 < course.max_grade < 0.07
    assert course.raw_climbing_m > 1.5 * 300.0
    middle = (course.distance_m[:-1] > 2000) & (course.distance_m[:-1] < 5000)
    assert np.median(course.grade[middle]) == pytest.approx(0.06, abs=0.003)
    spacing_m = np.diff(course.distance_m)
    assert np.allclose(spacing_m, spacing_m[0]) and spacing_m[0] <= 25.0


def test_cleaning_clips_grades_to_25_percent():
    # A 40 % wall of 200 m cannot be ridden as recorded: every section is clipped to 25 %.
    distance_m = np.arange(0.0, 2001.0, 10.0)
    elevation_m = np.where(distance_m < 1000, 0.0, np.minimum(distance_m - 1000, 200) * 0.4)
    profile = clean_elevation(distance_m, elevation_m, smoothing_m=0.0)
    grade = np.diff(profile.elevation_m) / np.diff(profile.distance_m)
    assert grade.max() == pytest.approx(0.25)
    assert profile.clipped_sections == 20  # 200 m of wall at the file's 10 m points
    assert climbing_m(profile.elevation_m) == pytest.approx(20 * 10 * 0.25)


def test_monotone_ramp_keeps_its_height_at_both_ends():
    # A course that starts and ends on the 6 % climb: point reflection at the ends keeps the
    # grade up to the line, so the climbing stays 0.06 × 3000 = 180 m and the end grades 6 %.
    distance_m = np.arange(0.0, 3001.0, 10.0)
    profile = clean_elevation(distance_m, 0.06 * distance_m)
    grade = np.diff(profile.elevation_m) / np.diff(profile.distance_m)
    assert climbing_m(profile.elevation_m) == pytest.approx(180.0, abs=1e-6)
    assert grade[0] == pytest.approx(0.06, abs=1e-9) and grade[-1] == pytest.approx(0.06, abs=1e-9)


def _writes(ramp: dict[str, np.ndarray], tmp_path: Path) -> dict[str, Path]:
    """The ramp written in every format the test writers know."""
    positions = {key: ramp[key] for key in ("latitude_deg", "longitude_deg", "altitude_m")}
    time_s = ramp["time_s"]
    lines = np.column_stack((ramp["longitude_deg"], ramp["latitude_deg"], ramp["altitude_m"]))
    distance_m = np.arange(time_s.size) * STEP_M
    return {
        "gpx track": write_gpx(tmp_path / "track.gpx", time_s, None, **positions),
        "gpx route": write_gpx(tmp_path / "route.gpx", None, None, route=True, **positions),
        "gpx segments": write_gpx(
            tmp_path / "segments.gpx", time_s, None, segment_starts=(200, 450), **positions
        ),
        "tcx course": write_tcx(tmp_path / "course.tcx", time_s, None, course=True, **positions),
        "tcx activity": write_tcx(tmp_path / "ride.tcx", time_s, None, **positions),
        "fit activity": write_fit(
            tmp_path / "ride.fit", time_s, None, distance_m=distance_m, **positions
        ),
        "fit course": write_fit_course(tmp_path / "course.fit", time_s, **positions),
        "geojson collection": write_geojson(tmp_path / "c.geojson", [lines]),
        "geojson feature": write_geojson(tmp_path / "f.geojson", [lines], wrap="feature"),
        "geojson geometry": write_geojson(
            tmp_path / "g.json", [lines], wrap="geometry", multi=False
        ),
        "csv positions": write_course_csv(
            tmp_path / "positions.csv",
            lat=ramp["latitude_deg"],
            lon=ramp["longitude_deg"],
            ele=ramp["altitude_m"],
        ),
    }


def test_every_format_reads_back_the_same_course(ramp, tmp_path):
    # Every file holds the same 7 km meridian track and 300 m monotone climb. The length is the
    # meridian arc within 5 cm (FIT semicircles are 8e-8°, under 1 cm; TCX/GPX text is exact);
    # the climbing is 300 m within 0.2 m (FIT altitude is stored in steps of 0.2 m).
    length_m = expected_length_m(ramp)
    for label, path in _writes(ramp, tmp_path).items():
        course = read_course(path)
        assert course.length_m == pytest.approx(length_m, abs=0.05), label
        assert course.climbing_m == pytest.approx(300.0, abs=0.2), label
        assert course.heading_deg is not None and course.latitude_deg is not None, label


def test_distance_elevation_csv_reads_without_positions(tmp_path):
    # A 7 km distance/elevation table with the usual column spellings (km and feet converted):
    # the length is the last distance and the climb 300 m; no positions, no heading.
    distance_m = np.arange(0.0, 7001.0, 10.0)
    path = write_course_csv(
        tmp_path / "profile.csv",
        **{
            "Distance (km)": distance_m / 1000,
            "Elevation (ft)": ramp_profile_m(distance_m) / 0.3048,
        },
    )
    course = read_course(path)
    assert course.length_m == pytest.approx(7000.0, abs=1e-6)
    assert course.climbing_m == pytest.approx(300.0, abs=1e-6)
    assert course.heading_deg is None and course.latitude_deg is None
    assert course_summary(course)["has_positions"] is False


def test_duplicates_zero_length_steps_and_a_backward_jump_are_repaired(ramp, tmp_path):
    # Insert 3 exact duplicates, 2 repeated positions with another elevation, and one point
    # 5 m back along the meridian: each is removed and counted, and the length is the clean
    # track's meridian arc again (within 1 mm).
    lat, lon, ele = (list(ramp[key]) for key in ("latitude_deg", "longitude_deg", "altitude_m"))
    for index in (100, 300, 500):
        lat.insert(index, lat[index])
        lon.insert(index, lon[index])
        ele.insert(index, ele[index])
    for index in (200, 400):
        lat.insert(index + 1, lat[index])
        lon.insert(index + 1, lon[index])
        ele.insert(index + 1, ele[index] + 3.0)
    back = 600  # after point `back`, a point halfway back to the one before it
    lat.insert(back + 1, (lat[back] + lat[back - 1]) / 2)
    lon.insert(back + 1, LONGITUDE_DEG)
    ele.insert(back + 1, ele[back])
    path = write_gpx(
        tmp_path / "glitches.gpx", None, None, latitude_deg=lat, longitude_deg=lon, altitude_m=ele
    )
    course = read_course(path)
    assert course.length_m == pytest.approx(expected_length_m(ramp), abs=1e-3)
    repairs = " | ".join(course.repairs)
    assert "removed 3 duplicate points" in repairs
    assert "removed 2 zero-length steps" in repairs
    assert "removed 1 point that jumped back along the track" in repairs


def test_hairpin_is_not_a_backward_jump():
    # Out 300 m north, a 180° turn over a 20 m semicircle, back 300 m south: the points on the
    # bend turn by 18° each and the track then goes on backwards, so nothing is removed and the
    # length is 600 m + π × 10 m within the chord error of the bend (under 0.1 m).
    north_m = np.concatenate(
        (np.arange(0, 300, 10.0), 300 + 10 * np.sin(np.linspace(0, np.pi, 11)))
    )
    east_m = np.concatenate((np.zeros(30), 10 - 10 * np.cos(np.linspace(0, np.pi, 11))))
    north_m = np.concatenate((north_m, np.arange(290, -1, -10.0)))
    east_m = np.concatenate((east_m, np.full(30, 20.0)))
    latitude_deg = latitude_after_m(north_m)
    longitude_deg = LONGITUDE_DEG + np.degrees(
        east_m / (WGS84_A_M * math.cos(math.radians(START_LATITUDE_DEG)))
    )
    course = course_from_track(
        elevation_m=np.zeros(north_m.size), latitude_deg=latitude_deg, longitude_deg=longitude_deg
    )
    assert course.repairs == ()
    assert course.length_m == pytest.approx(600 + math.pi * 10, abs=0.3)


def test_multilinestring_parts_out_of_order_and_reversed_are_joined(ramp, tmp_path):
    # The track cut into three lines sharing their join points, stored as [third, first
    # reversed, second]: joined back into the file's track, the length is the whole meridian arc.
    points = np.column_stack((ramp["longitude_deg"], ramp["latitude_deg"], ramp["altitude_m"]))
    first, second, third = points[:201], points[200:451], points[450:]
    path = write_geojson(tmp_path / "parts.geojson", [third, first[::-1], second])
    course = read_course(path)
    assert course.length_m == pytest.approx(expected_length_m(ramp), abs=1e-3)
    assert course.climbing_m == pytest.approx(300.0, abs=1e-6)
    assert "put the 3 lines of the course in track order" in course.repairs
    assert "reversed 1 of the 3 lines, which ran the wrong way" in course.repairs
    assert course.heading_deg[0] == pytest.approx(0.0, abs=1e-6)  # it runs north, as the file


def test_a_few_missing_elevations_are_interpolated_many_are_refused(ramp, tmp_path):
    # 5 % of the points without <ele> (at most 10 % is accepted): interpolated on the distance,
    # so the monotone climb is still 300 m; 20 % missing is refused.
    altitude_m = ramp["altitude_m"].copy()
    altitude_m[::20] = np.nan
    positions = {"latitude_deg": ramp["latitude_deg"], "longitude_deg": ramp["longitude_deg"]}
    path = write_gpx(tmp_path / "few.gpx", None, None, altitude_m=altitude_m, **positions)
    course = read_course(path)
    assert course.climbing_m == pytest.approx(300.0, abs=1e-6)
    assert any("interpolated the elevation of 36 points of 701" in note for note in course.repairs)
    altitude_m[::5] = np.nan
    path = write_gpx(tmp_path / "many.gpx", None, None, altitude_m=altitude_m, **positions)
    with pytest.raises(InputError, match=r"many\.gpx has no elevation at 141 of its 701 points"):
        read_course(path)


GPX_START = '<?xml version="1.0"?><gpx version="1.1" xmlns="http://www.topografix.com/GPX/1/1">'


@pytest.mark.parametrize(
    ("filename", "content", "message"),
    [
        ("cut.gpx", GPX_START + '<trk><trkseg><trkpt lat="45" lon="6"><ele>1', "not complete"),
        ("noise.gpx", bytes(range(256)) * 4, "noise.gpx is not a GPX file"),
        (
            "noise.geojson",
            b"\x8f\x3a\x11\x00" + bytes(range(256)),
            "noise.geojson is not a GeoJSON",
        ),
        (
            "bomb.gpx",
            '<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaaaaaaaa">'
            '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]><gpx>&b;</gpx>',
            "bomb.gpx contains XML entity declarations",
        ),
        (
            "one.gpx",
            GPX_START
            + '<trk><trkseg><trkpt lat="45" lon="6"><ele>1</ele></trkpt></trkseg></trk></gpx>',
            "one.gpx has 1 usable point",
        ),
        (
            "flat.gpx",
            GPX_START + '<trk><trkseg><trkpt lat="45" lon="6"></trkpt>'
            '<trkpt lat="45.01" lon="6"></trkpt></trkseg></trk></gpx>',
            "flat.gpx has no elevation",
        ),
        ("short.csv", "distance_m,elevation_m\n0,100\n50,101\n99,102\n", "short.csv is 99 m long"),
        (
            "gap.csv",
            "distance_m,elevation_m\n0,100\n500,101\n1000,\n1500,103\n",
            "no number in its elevation_m column at row 3",
        ),
        (
            "nan.csv",
            "distance,ele\n0,100\nnan,101\n1000,102\n",
            "no number in its distance column at row 2",
        ),
        (
            "back.csv",
            "distance_m,elevation_m\n0,100\n500,101\n400,102\n1500,103\n",
            "row 3 has 400 m after 500 m",
        ),
        ("list.json", "[1, 2, 3]", "list.json is JSON but not GeoJSON"),
        ("thing.geojson", '{"type": "Topology", "objects": {}}', "thing.geojson is JSON but not"),
        (
            "empty.geojson",
            '{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": null}]}',
            "empty.geojson has no LineString or MultiLineString coordinates",
        ),
        (
            "flat.geojson",
            '{"type": "LineString", "coordinates": [[6, 45], [6, 45.01]]}',
            "flat.geojson has no elevation",
        ),
        ("cut.geojson", '{"type": "LineString", "coordinates": [[6, 45, 1], [6', "not complete"),
    ],
)
def test_bad_files_are_refused_with_one_line_naming_the_file(filename, content, message):
    data = content.encode() if isinstance(content, str) else content
    with pytest.raises(InputError, match=message) as caught:
        read_course_bytes(data, filename)
    assert "\n" not in str(caught.value)
    assert filename in str(caught.value)


def test_round_trip_through_every_export_format(ramp, tmp_path):
    # Export then import: the length agrees within 0.1 m (the 25 m chords of a straight track
    # equal it) and the monotone climb stays 300 m within 0.05 m (elevation written to 1 cm).
    course = course_from_track(
        elevation_m=ramp["altitude_m"],
        latitude_deg=ramp["latitude_deg"],
        longitude_deg=ramp["longitude_deg"],
        name="ramp & co",
    )
    for format in ("csv", "gpx", "geojson"):
        path = tmp_path / f"ramp.{format}"
        write_course(course, path, format)
        again = read_course(path)
        assert again.length_m == pytest.approx(course.length_m, abs=0.1), format
        assert again.climbing_m == pytest.approx(course.climbing_m, abs=0.05), format
    assert read_course(tmp_path / "ramp.geojson").name == "ramp & co"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ramp.csv", "ramp.geojson", "ramp.gpx"]


def test_write_to_streams_and_refuse_positions_formats_without_positions():
    distance_m = np.arange(0.0, 1001.0, 25.0)
    course = Course(distance_m=distance_m, elevation_m=0.05 * distance_m, name="profile")
    text = io.StringIO()
    write_course(course, text, "csv")
    lines = text.getvalue().splitlines()
    assert lines[0] == "distance_m,elevation_m" and lines[-1] == "1000.00,50.00"
    binary = io.BytesIO()
    write_course(course, binary, "csv")
    assert binary.getvalue().decode() == text.getvalue()
    for format in ("gpx", "geojson"):
        with pytest.raises(InputError, match=r"has no positions .* export it as csv"):
            write_course(course, io.StringIO(), format)


def test_failed_write_leaves_the_old_file(tmp_path, monkeypatch):
    # The temporary file is renamed over the target only when complete: a failure leaves the
    # previous file as it was and no temporary file behind.
    path = tmp_path / "course.csv"
    path.write_text("old\n")
    distance_m = np.arange(0.0, 1001.0, 25.0)
    course = Course(distance_m=distance_m, elevation_m=np.zeros(distance_m.size))

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("pacinglab.text.os.replace", broken)
    with pytest.raises(OSError, match="disk full"):
        write_course(course, path)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["course.csv"]


def test_summary_has_exactly_the_json_keys(ramp):
    course = course_from_track(
        elevation_m=ramp["altitude_m"],
        latitude_deg=ramp["latitude_deg"],
        longitude_deg=ramp["longitude_deg"],
        name="ramp",
    )
    summary = course_summary(course)
    assert set(summary) == {
        "length_m",
        "climbing_m",
        "raw_climbing_m",
        "max_grade",
        "min_grade",
        "steepest_climb_100m",
        "steepest_descent_100m",
        "points",
        "repairs",
        "name",
        "has_positions",
    }
    json.dumps(summary)
    assert summary["raw_climbing_m"] == pytest.approx(300.0)  # exact elevations: raw = cleaned
    # 7000.04 m (the meridian radius grows northward) in sections of at most 25 m: 281 of them
    assert summary["points"] == course.points == 282
    # 6 % per 10 m of construction; the geodesic step is 10 m within 6 µm, hence 1e-6
    assert summary["max_grade"] == pytest.approx(0.06, abs=1e-6)
    assert summary["min_grade"] == pytest.approx(0.0, abs=1e-9)
    # one 7 km ramp: over any 100 m of it the same 6 %, and no descent
    assert summary["steepest_climb_100m"] == pytest.approx(0.06, abs=1e-6)
    assert summary["steepest_descent_100m"] == pytest.approx(0.0, abs=1e-6)


def test_the_steepest_grade_over_100_m_is_not_one_steep_step():
    """A flat road with one 25 m step at 18.8 % (Monaco–Nice's steepest step): the section
    grade says 18.8 %; over 100 m the steepest mean is 18.8 % × 25 / 100 = 4.7 %, and the
    same step down is a 4.7 % descent. Against the brute-force mean over every start 1 cm
    apart, which can only fall short of the exact extreme."""
    from pacinglab.physics.course import steepest_grades

    distance_m = np.arange(0.0, 1000.1, 25.0)
    elevation_m = np.zeros_like(distance_m)
    elevation_m[distance_m >= 400.0] += 0.188 * 25.0
    elevation_m[distance_m >= 700.0] -= 0.188 * 25.0
    grade = np.diff(elevation_m) / np.diff(distance_m)
    assert grade.max() == pytest.approx(0.188) and grade.min() == pytest.approx(-0.188)
    climb, descent = steepest_grades(distance_m, elevation_m)
    assert (climb, descent) == (pytest.approx(0.047, abs=1e-12), pytest.approx(-0.047, abs=1e-12))
    starts = np.arange(0.0, 900.0 + 1e-9, 0.01)
    brute = (
        np.interp(starts + 100.0, distance_m, elevation_m)
        - np.interp(starts, distance_m, elevation_m)
    ) / 100.0
    assert brute.max() <= climb + 1e-12 and brute.max() == pytest.approx(climb, abs=1e-9)
    assert brute.min() >= descent - 1e-12 and brute.min() == pytest.approx(descent, abs=1e-9)


def test_the_steepest_grade_of_a_profile_shorter_than_100_m_is_over_all_of_it():
    from pacinglab.physics.course import steepest_grades

    assert steepest_grades(np.array([0.0, 30.0, 60.0]), np.array([0.0, 3.0, 1.8])) == (
        pytest.approx(0.03),
        pytest.approx(0.03),
    )
    assert all(math.isnan(g) for g in steepest_grades(np.array([0.0]), np.array([5.0])))


def test_no_smoothing_round_trips_a_course_through_its_export():
    # 6 clean points 2.4 km apart: at σ = 0 the course holds them exactly, with points on the
    # straight lines between them every 25 m (96 sections of each 2.4 km gap); written as CSV
    # (centimetres) and read back at σ = 0, it is the same course to the centimetre.
    given_m = [0.0, 2400.0, 4800.0, 7200.0, 9600.0, 12000.0]
    heights_m = [100.0, 160.0, 220.0, 280.0, 200.0, 120.0]
    text = "distance_m,elevation_m\n" + "".join(
        f"{d:g},{e:g}\n" for d, e in zip(given_m, heights_m, strict=True)
    )
    course = read_course_bytes(text.encode(), "six.csv", smoothing_m=0.0)
    assert course.points == 5 * 96 + 1
    at = np.searchsorted(course.distance_m, given_m)
    assert course.distance_m[at].tolist() == given_m
    assert course.elevation_m[at].tolist() == heights_m
    assert course.climbing_m == pytest.approx(180.0, abs=1e-9)
    assert course.raw_distance_m.tolist() == given_m
    out = io.StringIO()
    write_course(course, out, "csv")
    again = read_course_bytes(out.getvalue().encode(), "again.csv", smoothing_m=0.0)
    assert again.points == course.points
    assert np.allclose(again.distance_m, course.distance_m, atol=0.005)
    assert np.allclose(again.elevation_m, course.elevation_m, atol=0.005)


def test_the_given_points_grid_keeps_each_point_and_splits_only_long_gaps():
    # gaps of 10, 50, 1 and 80 m at 25 m spacing: 50 m splits in two, 80 m in four (20 m each)
    grid_m = given_points_grid_m(np.array([0.0, 10.0, 60.0, 61.0, 141.0]), 25.0)
    assert grid_m.tolist() == [0.0, 10.0, 35.0, 60.0, 61.0, 81.0, 101.0, 121.0, 141.0]
