"""One problem, one truth: a solve's plan and every file of it are ridden on the problem that was
solved (its corner caps and its start), and a re-plan's figures name their clock and cover only
what is left, in course distances.

The reason each number is right: the optimum is the fastest plan of its problem, so a plan that
simplifies it, ridden on the same road, cannot finish earlier than the optimum by more than the
`default` preset's stated accuracy (0.2 % of the finish, docs/solver.md). A plan ridden without
the corner caps the solve kept gains the braking the solve paid for and "beats" the optimum.
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.athlete_profile import parse_athlete
from pacinglab.plans import segment_solution
from pacinglab.plans.files import plan_file
from pacinglab.solver.request import SolveRequest

from support.descents import ACCURACY, hairpin_descent, write_hairpin
from support.subjects import TABLE_II

SUB_14 = parse_athlete({**TABLE_II[14], "mass_kg": 62.0}, source="Table II subject 14")
COURSE = hairpin_descent()
CLOCK = re.compile(r"(\d+):(\d\d):(\d\d)")


def seconds_of(clock: str) -> int:
    hours, minutes, seconds = (int(part) for part in CLOCK.fullmatch(clock).groups())
    return 3600 * hours + 60 * minutes + seconds


@pytest.fixture(scope="module")
def solved():
    """The hairpin solved for subject 14 from the start, and from 1 km at 12 m/s with 3 kJ of
    W' after 100 s ridden (a re-plan)."""
    whole = SolveRequest.from_options(COURSE, SUB_14, {}).validate()
    replan = SolveRequest.from_options(
        COURSE,
        SUB_14,
        {"from_distance_m": 1000.0, "v0_mps": 12.0, "w0_j": 3000.0, "elapsed_s": 100.0},
    ).validate()
    return {
        name: (request, request.solve()) for name, request in (("whole", whole), ("replan", replan))
    }


def test_the_hairpin_caps_bind_so_a_plan_without_them_would_beat_the_optimum(solved):
    _, solution = solved["whole"]
    record = solution.speed_limits
    assert record["binding"], "the hairpin's cap must bind for this test to mean anything"
    assert record["time_without_s"] < solution.total_time_s - 5.0


@pytest.mark.parametrize("name", ["whole", "replan"])
def test_the_plan_is_ridden_on_the_solved_problem_and_never_beats_it(solved, name):
    request, solution = solved[name]
    plan = segment_solution(solution, request.problem)
    assert plan.cost is not None and not plan.cost.over_limit
    assert plan.solution_time_s == solution.total_time_s
    assert plan.cost.cost_percent >= -100.0 * ACCURACY
    # the plan's own ride on the problem, checked by riding its targets again
    again = request.problem.ride(plan.power_plan(), enforce_power_limit=False)
    assert again.total_time_s == pytest.approx(plan.total_time_s, rel=1e-9)


@pytest.mark.parametrize("name", ["whole", "replan"])
def test_every_file_states_the_plan_ridden_and_the_solution(solved, name):
    request, solution = solved[name]
    plan = segment_solution(solution, request.problem)
    ridden = plan.finish_statement()
    gap_s = plan.total_time_s - solution.total_time_s
    assert f"({gap_s:+.1f} s," in ridden
    texts = {
        "zwo": ET.fromstring(plan_file("zwo", plan, COURSE)).findtext("description"),
        "erg": plan_file("erg", plan, COURSE),
        "mrc": plan_file("mrc", plan, COURSE),
        "gpx": plan_file("gpx", plan, COURSE),
        "html": plan_file("html", plan, COURSE),
        "segments-json": json.loads(plan_file("segments-json", plan, COURSE))["finish"],
    }
    messages, errors = Decoder(Stream.from_byte_array(bytearray(plan_file("fit", plan)))).read()
    assert errors == []
    texts["fit"] = messages["workout_mesgs"][0]["wkt_description"]
    for fmt, text in texts.items():
        assert ridden in text.replace("&#x27;", "'"), fmt


def test_a_replan_covers_only_what_is_left_in_course_distances(solved):
    request, solution = solved["replan"]
    plan = segment_solution(solution, request.problem)
    assert plan.start_m == 1000.0 and plan.end_m == pytest.approx(COURSE.distance_m[-1])
    assert plan.elapsed_s == 100.0
    zwo = ET.fromstring(plan_file("zwo", plan, COURSE)).findtext("description")
    assert f"{plan.length_m / 1000:.1f} km (km 1.0–{plan.end_m / 1000:.1f})" in zwo
    assert "from km 1.0" in plan.finish_statement()
    course_clock = seconds_of(CLOCK.search(plan.finish_statement().split("finish ")[1]).group(0))
    assert course_clock == pytest.approx(100.0 + plan.total_time_s, abs=1.0)
    messages, errors = Decoder(
        Stream.from_byte_array(bytearray(plan_file("fitcourse", plan, COURSE)))
    ).read()
    assert errors == []
    distances = [record["distance"] for record in messages["record_mesgs"]]
    assert distances[0] == pytest.approx(1000.0, abs=0.01)
    assert distances[-1] == pytest.approx(plan.end_m, abs=0.01)
    points = [point["distance"] for point in messages["course_point_mesgs"]]
    starts = [segment.start_m for segment in plan.segments]
    assert points == pytest.approx([*starts, plan.end_m], abs=0.01)  # and the finish
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    track = ET.fromstring(plan_file("gpx", plan, COURSE)).findall(".//g:trkpt", ns)
    first = float(track[0].get("lat")), float(track[0].get("lon"))
    at_1km = (
        np.interp(1000.0, COURSE.distance_m, COURSE.latitude_deg),
        np.interp(1000.0, COURSE.distance_m, COURSE.longitude_deg),
    )
    assert first == pytest.approx(at_1km, abs=1e-6)


def test_pacinglab_plan_rides_the_solved_problem(cli, tmp_path):
    # The command line, end to end: the plan `pacinglab plan --course` prints is ridden on the
    # solve's problem, so it cannot beat the solve's finish by more than the solver's accuracy.
    course = write_hairpin(tmp_path / "hairpin.geojson")
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps({**TABLE_II[14], "mass_kg": 62.0}))
    result = tmp_path / "result.json"
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "-o", result)
    assert code == 0, err
    solved_s = json.loads(result.read_text())["total_time_s"]
    code, out, err = cli(
        "plan", "--solve", result, "--course", course, "--format", "zwo", "-o", tmp_path / "p.zwo"
    )
    assert code == 0, err
    ridden = re.search(r"ridden in the simulator[^:]*: (\d+:\d\d:\d\d), ([+-][\d.]+) s", out)
    assert ridden, out
    assert float(ridden.group(2)) >= -ACCURACY * solved_s
    assert abs(seconds_of(ridden.group(1)) - (solved_s + float(ridden.group(2)))) <= 1.0


def test_a_replans_speed_limit_line_names_its_clock(cli, tmp_path):
    course = write_hairpin(tmp_path / "hairpin.geojson")
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps({**TABLE_II[14], "mass_kg": 62.0}))
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--from-distance-m", "1000",
        "--v0-mps", "12", "--w0-j", "3000", "--elapsed-s", "100",
    )  # fmt: skip
    assert code == 0, err
    finish = re.search(r"finish (\d+:\d\d:\d\d) from the course start", out)
    limits = re.search(r"speed limits: finish (\d+:\d\d:\d\d) from the course start with them", out)
    assert finish and limits, out
    assert finish.group(1) == limits.group(1)
