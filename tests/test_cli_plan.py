"""`pacinglab plan`: a solve's result written as a plan, and the mistakes it refuses."""

from __future__ import annotations

import csv
import json
import re
import xml.etree.ElementTree as ET

import pytest

from pacinglab.cli import main
from pacinglab.io.courses import write_course

from support.course_rides import write_course as write_winding_course
from support.plan_courses import plan_course
from support.subjects import TABLE_II


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """A 5 km rolling course, subject 14's athlete file and its solve's result.json."""
    folder = tmp_path_factory.mktemp("plan")
    course = folder / "rolling.csv"
    write_course(plan_course("rolling", 5000.0), course)
    athlete = folder / "athlete.json"
    athlete.write_text(json.dumps({**TABLE_II[14], "mass_kg": 62.0}))
    result = folder / "result.json"
    assert (
        main(["solve", "--course", str(course), "--athlete", str(athlete), "-o", str(result)]) == 0
    )
    return {"course": course, "athlete": athlete, "result": result, "folder": folder}


def test_a_zwift_workout_of_the_default_count(cli, solved, tmp_path):
    out = tmp_path / "plan.zwo"
    code, stdout, err = cli("plan", "--solve", solved["result"], "--format", "zwo", "-o", out)
    assert code == 0, err
    steps = ET.parse(out).getroot().find("workout").findall("SteadyState")
    # 5 km: at most one segment per whole 1.6 km, 3; fewer when merging more costs little;
    # and a trainer's steps last 30 s or more (shorter segments merged)
    assert 1 <= len(steps) <= 3
    assert min(float(step.get("Duration")) for step in steps) >= 30.0
    segments = int(re.search(rf"wrote {re.escape(str(out))}: (\d+) segments \(zwo", stdout)[1])
    assert len(steps) <= segments <= 3
    if len(steps) < segments:
        assert f"(zwo, {len(steps)} steps: those under 30 s merged)" in stdout
    assert "FTP = CP = 242 W" in stdout
    assert "give --course COURSE" in stdout


def test_a_fit_workout_decodes_with_garmins_sdk(cli, solved, tmp_path):
    from garmin_fit_sdk import Decoder, Stream

    out = tmp_path / "plan.fit"
    code, _, err = cli("plan", "--solve", solved["result"], "--format", "fit", "-o", out)
    assert code == 0, err
    messages, errors = Decoder(Stream.from_file(str(out))).read()
    assert errors == []
    steps = messages["workout_step_mesgs"]
    assert sum(step["duration_distance"] for step in steps) == pytest.approx(5000.0, abs=0.05)


def test_with_the_course_the_plan_is_ridden_and_its_cost_printed(cli, solved, tmp_path):
    out = tmp_path / "plan.csv"
    code, stdout, err = cli(
        "plan", "--solve", solved["result"], "--segments", "4", "--format", "segments-csv",
        "-o", out, "--course", solved["course"],
    )  # fmt: skip
    assert code == 0, err
    rows = list(csv.DictReader(out.open()))
    assert len(rows) <= 4
    assert float(rows[-1]["end_m"]) == 5000.0
    assert "ridden in the simulator on the solve's problem:" in stdout
    assert "against the full solution" in stdout


def test_the_step_formats_are_the_solutions_steps(cli, solved, tmp_path):
    result = json.loads(solved["result"].read_text())
    out = tmp_path / "steps.csv"
    code, _, err = cli("plan", "--solve", solved["result"], "--format", "csv", "-o", out)
    assert code == 0, err
    lines = out.read_text().splitlines()
    assert lines[0] == "distance_m,power_w,speed_mps,time_s,w_j,mode"
    assert len(lines) - 1 == len(result["power_w"])
    out = tmp_path / "steps.json"
    assert cli("plan", "--solve", solved["result"], "--format", "json", "-o", out)[0] == 0
    document = json.loads(out.read_text())
    assert document["total_time_s"] == result["total_time_s"]
    assert [step["power_w"] for step in document["steps"]] == result["power_w"]


def test_gpx_of_a_course_with_positions(cli, solved, tmp_path):
    course = write_winding_course(tmp_path / "winding.geojson")
    result = tmp_path / "winding.json"
    code, _, err = cli("solve", "--course", course, "--athlete", solved["athlete"], "-o", result)
    assert code == 0, err
    out = tmp_path / "plan.gpx"
    code, _, err = cli("plan", "--solve", result, "--format", "gpx", "-o", out, "--course", course)
    assert code == 0, err
    root = ET.parse(out).getroot()
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    waypoints = root.findall("g:wpt", ns)
    assert waypoints and root.findall("g:trk/g:trkseg/g:trkpt", ns)
    # the FIT course of the same plan: a course point per segment, at the GPX waypoints
    from garmin_fit_sdk import Decoder, Stream

    fit = tmp_path / "plan-course.fit"
    code, _, err = cli(
        "plan", "--solve", result, "--format", "fitcourse", "-o", fit, "--course", course
    )
    assert code == 0, err
    messages, errors = Decoder(Stream.from_file(str(fit))).read()
    assert errors == [] and messages["file_id_mesgs"][0]["type"] == "course"
    points = messages["course_point_mesgs"]
    # one point per waypoint, named by its segment's target in at most 15 characters, and
    # the finish, with the solve's time
    assert len(points) == len(waypoints) + 1
    assert all(
        re.fullmatch(r"\d+ W [a-z]+", p["name"]) and len(p["name"]) <= 15 for p in points[:-1]
    )
    assert re.fullmatch(r"solve \d:\d\d:\d\d", points[-1]["name"])
    semicircle = 180.0 / 2**31
    for point, waypoint in zip(points[:-1], waypoints, strict=True):
        assert point["position_lat"] * semicircle == pytest.approx(float(waypoint.get("lat")),
                                                                   abs=1e-7)  # fmt: skip
    # and the printable sheet: one table row per segment
    sheet = tmp_path / "plan.html"
    code, _, err = cli(
        "plan", "--solve", result, "--format", "html", "-o", sheet, "--course", course
    )
    assert code == 0, err
    assert sheet.read_text().count("<tr>") == len(waypoints) + 1


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--segments", "0"], "--segments is 0; give a whole number of segments from 1 to 100"),
        (["--segments", "101"], "--segments is 101; give a whole number of segments from 1 to"),
        (["--format", "gpx"], "--format gpx draws the course (the route, or the elevation"),
        (["--format", "fitcourse"], "--format fitcourse draws the course"),
        (["--format", "html"], "give --course COURSE (the solved course)"),
        (["--format", "csv", "--segments", "5"], "which --segments does not change"),
    ],
)
def test_impossible_requests_exit_2(cli, solved, tmp_path, extra, expected):
    argv = ["plan", "--solve", solved["result"], "-o", tmp_path / "out", *extra]
    if "--format" not in extra:
        argv += ["--format", "zwo"]
    code, _, err = cli(*argv)
    assert code == 2
    assert expected in err


@pytest.mark.parametrize(
    ("name", "content", "expected"),
    [
        ("course.csv", "distance_m,elevation_m\n0,0\n100,1\n", "is not a JSON solution (it starts"),
        ("athlete.json", None, "is an athlete file (cp_w, awc_j, …), not a solve's result"),
        ("route.geojson", '{"type": "FeatureCollection", "features": []}', "is a GeoJSON course"),
        ("missing.json", "", "does not exist"),
    ],
)
def test_a_file_that_is_not_a_result_is_refused_saying_what_it_is(
    cli, solved, tmp_path, name, content, expected
):
    path = solved["athlete"] if content is None else tmp_path / name
    if content:
        path.write_text(content)
    code, _, err = cli("plan", "--solve", path, "--format", "zwo", "-o", tmp_path / "out.zwo")
    assert code == 2
    assert expected in err
    assert "pacinglab solve" in err or "does not exist" in err


def test_another_course_than_the_one_solved_is_refused(cli, solved, tmp_path):
    other = tmp_path / "flat.csv"
    write_course(plan_course("flat", 5000.0), other)
    code, _, err = cli(
        "plan", "--solve", solved["result"], "--format", "erg", "-o", tmp_path / "p.erg",
        "--course", other,
    )  # fmt: skip
    assert code == 2
    assert "the course is not the one solved" in err


def test_a_result_without_its_athlete_needs_the_athlete_file(cli, solved, tmp_path):
    document = json.loads(solved["result"].read_text())
    del document["provenance"]
    bare = tmp_path / "bare.json"
    bare.write_text(json.dumps(document))
    argv = ["plan", "--solve", bare, "--format", "mrc", "-o", tmp_path / "p.mrc"]
    code, _, err = cli(*argv)
    assert code == 2
    assert "does not record the athlete it was solved for; give --athlete" in err
    code, _, err = cli(*argv, "--athlete", solved["athlete"])
    assert code == 0, err
    assert "FTP = 242" in (tmp_path / "p.mrc").read_text()


def test_the_json_that_solve_prints_is_a_result_too(cli, solved, tmp_path):
    code, printed, err = cli("solve", "--course", solved["course"], "--athlete", solved["athlete"],
                             "--json")  # fmt: skip
    assert code == 0, err
    result = tmp_path / "printed.json"
    result.write_text(printed)
    out = tmp_path / "plan.erg"
    code, _, err = cli("plan", "--solve", result, "--format", "erg", "-o", out)
    assert code == 0, err
    assert "MINUTES WATTS" in out.read_text()


def test_the_cli_names_the_formats_of_the_plan_files():
    from pacinglab.cli.plan import SEGMENT_FORMATS
    from pacinglab.plans.files import SEGMENT_FORMAT_NAMES

    assert SEGMENT_FORMATS == SEGMENT_FORMAT_NAMES


def test_plan_json_says_what_it_wrote_and_what_it_costs(cli, solved, tmp_path):
    out = tmp_path / "plan.zwo"
    code, stdout, err = cli(
        "plan", "--solve", solved["result"], "--format", "zwo", "-o", out,
        "--course", solved["course"], "--json",
    )  # fmt: skip
    assert code == 0, err
    report = json.loads(stdout)
    steps = ET.parse(out).getroot().find("workout").findall("SteadyState")
    assert (report["output"], report["format"]) == (str(out), "zwo")
    assert report["trainer_steps"] == len(steps) <= report["segments"]
    ridden = report["ridden"]
    # the cost is the ridden plan's time against the full solution's
    total_s = json.loads(solved["result"].read_text())["total_time_s"]
    assert ridden["cost_s"] == pytest.approx(ridden["total_time_s"] - total_s, abs=1e-6)
    assert report["critical_power_w"] == 242.0
    out = tmp_path / "plan.csv"
    code, stdout, err = cli("plan", "--solve", solved["result"], "--format", "csv", "-o", out,
                            "--json")  # fmt: skip
    assert code == 0, err
    steps = len(json.loads(solved["result"].read_text())["power_w"])
    assert json.loads(stdout) == {"output": str(out), "format": "csv", "steps": steps}


def test_a_plan_written_into_a_folder_is_named_for_the_athlete_and_the_course(
    cli, solved, tmp_path
):
    athlete = tmp_path / "zoe.json"
    athlete.write_text(json.dumps({**TABLE_II[14], "mass_kg": 62.0, "name": "Zoë Brûlé"}))
    folder = tmp_path / "out"
    folder.mkdir()
    code, stdout, err = cli(
        "plan", "--solve", solved["result"], "--format", "zwo", "-o", folder,
        "--athlete", athlete,
    )  # fmt: skip
    assert code == 0, err
    # the course's name as the result records it (the file's stem, rolling.csv): rolling
    course_name = json.loads(solved["result"].read_text())["provenance"]["course"]["name"]
    assert course_name == "rolling"
    written = folder / "zoe-brule_rolling_plan.zwo"
    assert [path.name for path in folder.iterdir()] == [written.name]
    assert f"wrote {written}:" in stdout
    assert ET.parse(written).getroot().tag == "workout_file"
    code, stdout, err = cli("plan", "--solve", solved["result"], "--format", "csv", "-o", folder)
    assert code == 0, err
    assert (folder / "athlete_rolling_steps.csv").exists()  # the result records no name
