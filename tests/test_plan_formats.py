"""Plan files written and read back by independent readers: CSV and JSON by the standard
library and the project's plan reader, ERG and MRC by a small reader below, ZWO and GPX by an
XML parser; the numbers must be the plan's to the files' rounding."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.io.plans import parse_power_plan
from pacinglab.physics.parameters import Physiology
from pacinglab.plans import segment_solution
from pacinglab.plans.formats import (
    erg_text,
    gpx_text,
    mrc_text,
    segments_csv,
    segments_json,
    zwo_text,
)
from pacinglab.plans.segments import SEGMENT_COLUMNS
from pacinglab.solver.solve import solve

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from support.readers import read_trainer_file
from support.subjects import TABLE_II

SUB_14 = Physiology(**TABLE_II[14])
METRES_PER_DEGREE = 111195.0
"""One degree of latitude on a sphere of 6371 km, m: the test course runs due north."""


@pytest.fixture(scope="module")
def course():
    flat = plan_course("rolling", 6000.0)
    latitude = 45.0 + flat.distance_m / METRES_PER_DEGREE
    return dataclasses.replace(
        flat, latitude_deg=latitude, longitude_deg=np.full(latitude.size, 7.0)
    )


@pytest.fixture(scope="module")
def plan(course):
    solution = solve(course, PLAN_RIDER, SUB_14)
    return segment_solution(solution, plan_problem(course, SUB_14), name="rolling 6 km")


def expected_steps(plan):
    """(start min, end min, watts) of every trainer step: the segments on their predicted
    times, each shorter than 30 s merged with the next (the last with the one before) at the
    two's time-weighted mean power, until none is shorter; and each step's cue, the cue of
    the longest segment in it."""
    ends = [s.end_time_s for s in plan.segments]
    steps = [
        [start, end, s.power_w, [(end - start, s.cue)]]
        for start, end, s in zip([0.0, *ends[:-1]], ends, plan.segments, strict=True)
    ]
    while len(steps) > 1:
        short = [i for i, (start, end, _, _) in enumerate(steps) if end - start < 30.0]
        if not short:
            break
        i = min(short[0], len(steps) - 2)
        (a0, a1, pa, ca), (b0, b1, pb, cb) = steps[i], steps[i + 1]
        steps[i : i + 2] = [[a0, b1, (pa * (a1 - a0) + pb * (b1 - b0)) / (b1 - a0), ca + cb]]
    starts, stops, watts, cues = zip(*steps, strict=True)
    longest = [max(cue, key=lambda pair: pair[0])[1] for cue in cues]
    return np.array(starts) / 60.0, np.array(stops) / 60.0, np.array(watts), longest


def test_trainer_steps_are_30_s_or_more_and_keep_the_plans_work_and_time(plan):
    segments = plan.segments
    short = [s for s, t0 in zip(segments, [0.0, *[x.end_time_s for x in segments]], strict=False)
             if s.end_time_s - t0 < 30.0]  # fmt: skip
    assert short, "the 6 km plan must have segments under 30 s for this test to test anything"
    starts, ends, watts, _ = expected_steps(plan)
    assert len(watts) < len(segments)
    assert np.all(ends - starts >= 0.5)  # minutes
    work_j = sum(s.power_w * (s.end_time_s - t0) for s, t0 in
                 zip(segments, [0.0, *[x.end_time_s for x in segments]], strict=False))  # fmt: skip
    assert float(np.sum(watts * (ends - starts) * 60.0)) == pytest.approx(work_j, rel=1e-12)
    assert ends[-1] * 60.0 == pytest.approx(plan.total_time_s, abs=1e-9)


def freewheeling(plan):
    """The plan with freewheel stretches in its last two segments: one 30-40 % of the way
    along, one from 60 % to the segment's end (0.1 m-rounding put to the test)."""
    segments = list(plan.segments)
    for j in (-2, -1):
        s = segments[j]
        stretches = ((s.start_m + 0.3 * s.length_m, s.start_m + 0.4 * s.length_m),
                     (s.start_m + 0.6 * s.length_m, s.end_m))  # fmt: skip
        segments[j] = dataclasses.replace(s, freewheel_m=stretches)
    return dataclasses.replace(plan, segments=tuple(segments))


def test_segment_csv_reads_back_with_every_column(plan):
    plan = freewheeling(plan)
    text = segments_csv(plan)
    assert text.splitlines()[0] == (
        "start_m,end_m,power_w,power_low_w,power_high_w,speed_mps,end_time_s,cue,freewheel_m"
    )
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == len(plan.segments)
    for row, segment in zip(rows, plan.segments, strict=True):
        for name in SEGMENT_COLUMNS[:-1]:
            if name == "power_w":
                # the target rounded down to 0.1 W, toward feasibility
                assert 0.0 <= segment.power_w - float(row[name]) < 0.1 + 1e-9
                continue
            # written with 1 decimal (3 for the speed): within half the last digit
            tolerance = 5e-4 if name == "speed_mps" else 0.05
            assert float(row[name]) == pytest.approx(getattr(segment, name), abs=tolerance)
        assert row["cue"] == segment.cue
        # "start-end;start-end" in metres to 0.1 m, empty for none
        cell = row["freewheel_m"]
        stretches = [[float(d) for d in part.split("-")] for part in cell.split(";") if cell]
        np.testing.assert_allclose(
            np.reshape(stretches, (-1, 2)), np.reshape(segment.freewheel_m, (-1, 2)), atol=0.05
        )
    assert sum(bool(row["freewheel_m"]) for row in rows) == 2


def test_the_segment_csv_read_as_a_plan_is_the_plans_own_ride(plan):
    # Read back by `pacinglab simulate --plan`'s reader, the CSV is the plan the cost rides,
    # `SegmentPlan.power_plan()`: the same edges (each within the file's 0.05 m rounding) and
    # the same powers (rounded down to 0.1 W), 0 W on the four freewheel stretches.
    plan = freewheeling(plan)
    expected = plan.power_plan()
    assert np.count_nonzero(expected.power_w == 0.0) == 4
    read = parse_power_plan(segments_csv(plan)).power_plan(plan.end_m)
    np.testing.assert_allclose(read.distance_m, expected.distance_m, atol=0.05)
    assert np.all(read.power_w <= expected.power_w)
    assert np.all(expected.power_w - read.power_w < 0.1 + 1e-9)
    assert np.array_equal(read.power_w == 0.0, expected.power_w == 0.0)
    # A file of the columns before freewheel_m pedals through: the segments' own edges.
    older = "\n".join(line.rsplit(",", 1)[0] for line in segments_csv(plan).splitlines())
    pedalled = parse_power_plan(older).power_plan(plan.end_m)
    assert pedalled.power_w.size == len(plan.segments) and np.all(pedalled.power_w > 0.0)


def test_segment_json_holds_the_rows_and_the_ftp(plan):
    document = json.loads(segments_json(plan))
    assert [list(row) for row in document["segments"]] == [list(SEGMENT_COLUMNS)] * len(
        plan.segments
    )
    assert document["segments"][-1]["power_w"] == plan.segments[-1].power_w
    assert document["critical_power_w"] == 242.0
    assert "FTP = CP = 242 W" in document["ftp"]
    assert document["cost"]["cost_s"] == plan.cost.cost_s


def test_erg_holds_each_target_from_its_predicted_start_to_its_end(plan):
    read = read_trainer_file(erg_text(plan))
    assert read["header"]["units"] == ["MINUTES", "WATTS"]
    assert read["header"]["FTP"] == "242"
    assert "FTP = CP = 242 W" in read["header"]["DESCRIPTION"]
    starts, ends, watts, cues = expected_steps(plan)
    rows = read["rows"]
    assert rows.shape == (2 * len(watts), 2)
    np.testing.assert_allclose(rows[0::2, 0], starts, atol=5e-5)  # 4 decimals of a minute
    np.testing.assert_allclose(rows[1::2, 0], ends, atol=5e-5)
    np.testing.assert_allclose(rows[0::2, 1], watts, atol=0.05)
    np.testing.assert_allclose(rows[1::2, 1], watts, atol=0.05)
    assert [message for _, message, _ in read["texts"]] == cues
    np.testing.assert_allclose([at for at, _, _ in read["texts"]], 60 * starts, atol=0.5)


def test_mrc_is_percent_of_the_ftp_it_states(plan):
    read = read_trainer_file(mrc_text(plan))
    assert read["header"]["units"] == ["MINUTES", "PERCENT"]
    ftp_w = float(read["header"]["FTP"])
    assert ftp_w == plan.critical_power_w == 242.0
    _, ends, watts, _ = expected_steps(plan)
    rows = read["rows"]
    np.testing.assert_allclose(rows[1::2, 0], ends, atol=5e-5)
    # 2 decimals of a percent of 242 W: within 0.005 % × 2.42 W = 0.0121 W
    np.testing.assert_allclose(rows[0::2, 1] * ftp_w / 100.0, watts, atol=0.0122)


def test_zwo_parses_as_xml_with_fractions_of_ftp_and_the_cues(plan):
    root = ET.fromstring(zwo_text(plan))
    assert root.tag == "workout_file"
    assert "FTP = CP = 242 W" in root.findtext("description")
    steps = root.find("workout").findall("SteadyState")
    _, ends, watts, cues = expected_steps(plan)
    assert len(steps) == len(watts)
    np.testing.assert_allclose(
        [float(s.get("Power")) * 242.0 for s in steps], watts, atol=0.5e-4 * 242.0
    )
    durations = np.array([float(s.get("Duration")) for s in steps])
    # whole seconds on the running clock: the total is the predicted time to 0.5 s
    assert durations.sum() == pytest.approx(plan.total_time_s, abs=0.5)
    np.testing.assert_allclose(np.cumsum(durations), 60 * ends, atol=0.5 + 1e-9)
    assert [s.find("textevent").get("message") for s in steps] == cues


def test_gpx_parses_with_the_track_and_a_waypoint_per_segment(plan, course):
    root = ET.fromstring(gpx_text(plan, course))
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    assert root.tag == "{http://www.topografix.com/GPX/1/1}gpx"
    points = root.findall("g:trk/g:trkseg/g:trkpt", ns)
    assert len(points) == course.points
    assert float(points[-1].get("lat")) == pytest.approx(45.0 + 6000.0 / METRES_PER_DEGREE)
    waypoints = root.findall("g:wpt", ns)
    assert [w.findtext("g:desc", namespaces=ns) for w in waypoints] == [
        s.cue for s in plan.segments
    ]
    # the course runs due north, so a waypoint's latitude gives back its distance (1e-7° ≈ 1 cm)
    at_m = [(float(w.get("lat")) - 45.0) * METRES_PER_DEGREE for w in waypoints]
    np.testing.assert_allclose(at_m, [s.start_m for s in plan.segments], atol=0.02)


def test_gpx_needs_a_course_with_positions(plan):
    with pytest.raises(InputError, match="has no positions"):
        gpx_text(plan, plan_course("flat", 6000.0))
