"""`pacinglab solve` and `pacinglab compare` end to end."""

import argparse
import json

import numpy as np
import pytest

from pacinglab.cli import build_parser
from pacinglab.solver.request import OPTION_NAMES
from pacinglab.text import clock_text

from support.writers import write_gpx


@pytest.fixture
def course(tmp_path):
    """3 km: 1 km flat, 1 km at 4 %, 1 km flat."""
    path = tmp_path / "course.csv"
    rows = ["distance_m,elevation_m"]
    rows += [f"{d},{100 + 0.04 * min(max(d - 1000, 0), 1000):.2f}" for d in range(0, 3001, 25)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_solve_writes_the_versioned_solution(cli, tmp_path, course, athlete):
    out_path = tmp_path / "result.json"
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "-o", out_path)
    assert code == 0, err
    assert "finish" in out and f"wrote {out_path}" in out
    document = json.loads(out_path.read_text())
    assert (document["format"], document["version"]) == ("pacinglab.solution", 1)
    steps = len(document["power_w"])
    for key in ("distance_m", "speed_mps", "w_j", "time_s"):
        assert len(document[key]) == steps + 1, key
    assert len(document["mode"]) == steps
    assert set(document["mode"]) <= {"max", "singular", "cp", "coast", "recover"}
    assert document["distance_m"][0] == 0.0 and document["distance_m"][-1] == pytest.approx(3000)
    assert document["time_s"][-1] == pytest.approx(document["total_time_s"], rel=1e-3)


def test_the_km_table_falls_at_whole_kilometres(cli, tmp_path, athlete):
    # 4996.5 m in the paper grid's 100 m steps is 50 steps of 99.93 m: the rows must read
    # 1.0 … 4.0 km (not 1.1 … 4.1, the edges after them) and the finish, at the times the
    # solution passes those distances, linear in distance between its step edges.
    path = tmp_path / "odd.csv"
    rows = ["distance_m,elevation_m"]
    rows += [
        f"{0.9993 * d:.2f},{100 + 0.02 * min(max(d - 1000, 0), 2000):.2f}"
        for d in range(0, 5001, 25)
    ]
    path.write_text("\n".join(rows) + "\n")
    out_path = tmp_path / "result.json"
    code, out, err = cli(
        "solve", "--course", path, "--athlete", athlete, "--preset", "paper", "-o", out_path
    )
    assert code == 0, err
    document = json.loads(out_path.read_text())
    assert np.diff(document["distance_m"]) == pytest.approx(99.93, abs=1e-9)
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.endswith("modes"))
    finish = next(i for i, line in enumerate(lines) if line.startswith("finish"))
    table = [line.split() for line in lines[header + 1 : finish]]
    assert [row[0] for row in table] == ["1.0", "2.0", "3.0", "4.0", "5.0"]
    marks_m = [1000.0, 2000.0, 3000.0, 4000.0, 4996.5]
    expected_s = np.interp(marks_m, document["distance_m"], document["time_s"])
    assert [row[1] for row in table] == [clock_text(seconds) for seconds in expected_s]


def test_replan_from_mid_course_covers_the_rest(cli, course, athlete):
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--from-distance-m", 1500,
        "--v0-mps", 8, "--w0-j", 3000, "--json",
    )  # fmt: skip
    assert code == 0, err
    document = json.loads(out)
    assert document["distance_m"][0] == pytest.approx(1500, abs=50)
    assert document["w_j"][0] == 3000
    assert document["start"]["distance_m"] == pytest.approx(document["distance_m"][0])


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--v0-mps", "-1"], "v0_mps = -1 is outside"),
        (["--w0-j", "90000"], "w0_j = 90000 J is outside 0–7841 J (0 up to the athlete's AWC"),
        (["--from-distance-m", "5000"], "is beyond the end of the course (3000 m)"),
        (["--v0-mps", "0"], "v0_mps = 0 is outside 0.1–30.0 m/s; 0.1 m/s is a standing start"),
        (["--elapsed-s", "60"], "elapsed_s = 60 s at the course start"),
        (["--preset", "huge"], "preset = 'huge' is not one of paper, default, fine"),
        (["--v-nodes", "1"], "node"),
    ],
)
def test_impossible_options_exit_2(cli, course, athlete, extra, expected):
    code, _, err = cli("solve", "--course", course, "--athlete", athlete, *extra)
    assert code == 2
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1


def test_an_unfinishable_wall_names_where(cli, tmp_path):
    # The import clips the wall to 25 %; a 190 kg rider and bike with a CP of 50 W and a
    # 500 J tank climbs it at CP at 50 / (190 g (0.25 + 0.004)) = 0.11 m/s: no finish.
    wall = tmp_path / "wall.csv"
    wall.write_text("distance_m,elevation_m\n0,0\n1000,0\n1200,100\n2000,100\n")
    weak = tmp_path / "weak.json"
    weak.write_text(json.dumps({"cp_w": 50, "awc_j": 500, "mass_kg": 150, "bike_mass_kg": 40}))
    code, _, err = cli("solve", "--course", wall, "--athlete", weak)
    assert code == 2
    assert "km" in err and "Traceback" not in err


def test_compare_against_a_recorded_ride(cli, tmp_path, athlete):
    # A ride recorded at a steady 200 W along the equator (positions every 10 m for 3 km) is
    # its own course; the optimal plan must beat both it and the best constant power.
    distance_m = np.arange(0.0, 3001.0, 10.0)
    time_s = distance_m / 8.0
    ride = write_gpx(
        tmp_path / "ride.gpx",
        time_s,
        np.full(distance_m.size, 200.0),
        latitude_deg=np.zeros_like(distance_m),
        longitude_deg=distance_m / 111_319.490793,
        altitude_m=np.full(distance_m.size, 50.0),
    )
    code, out, err = cli(
        "compare", "--course", ride, "--athlete", athlete, "--ride", ride, "--json"
    )
    assert code == 0, err
    document = json.loads(out)
    optimal = document["optimal"]["total_time_s"]
    assert optimal <= document["constant_power"]["total_time_s"] + 0.5
    self_paced = document["comparisons"]["self-paced"]
    assert self_paced["time_difference_s"] > 0
    # against each segment of the plan: 200 W and 8 m/s throughout, so each segment is ridden
    # at 200 W in its length over 8 m/s, and the segments add up to the ride's 375 s
    splits = document["segments"]
    assert splits and splits[0]["start_m"] == 0.0
    for split in splits:
        assert split["ridden_power_w"] == pytest.approx(200.0, abs=0.5)
        length_m = split["end_m"] - split["start_m"]
        assert split["ridden_time_s"] == pytest.approx(length_m / 8.0, abs=0.2)
    assert sum(s["ridden_time_s"] for s in splits) == pytest.approx(375.0, abs=0.5)
    # the planned times add up to the plan's own time: the optimum's and at most the 0.5 % a
    # default plan may cost (docs/plans.md)
    planned = sum(s["planned_time_s"] for s in splits)
    assert optimal - 1e-6 <= planned <= 1.005 * optimal

    # the same from the result file of a solve, against a plan of at most 3 segments, in words
    result = tmp_path / "result.json"
    assert cli("solve", "--course", ride, "--athlete", athlete, "-o", result)[0] == 0
    code, out, err = cli(
        "compare", "--course", ride, "--athlete", athlete, "--ride", ride,
        "--solve", result, "--segments", "3", "--json",
    )  # fmt: skip
    assert code == 0, err
    again = json.loads(out)
    assert again["optimal"]["total_time_s"] == pytest.approx(optimal)
    assert 1 <= len(again["segments"]) <= 3
    code, out, err = cli(
        "compare", "--course", ride, "--athlete", athlete, "--ride", ride, "--solve", result
    )
    assert code == 0, err
    assert "the ride against the plan's" in out
    code, _, err = cli("compare", "--course", ride, "--athlete", athlete, "--segments", "0")
    assert code == 2 and "--segments is 0" in err
    code, _, err = cli("compare", "--course", ride, "--athlete", athlete, "--solve", ride)
    assert code == 2 and "is not a JSON solution" in err


def table_rows(out: str) -> list[list[str]]:
    """The per-km rows of `pacinglab solve`'s table: km, time, avg W, km/h, W bal J, modes."""
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.split()[:2] == ["km", "time"])
    rows = []
    for line in lines[header + 1 :]:
        if line.startswith("finish"):
            return rows
        rows.append(line.split())
    raise AssertionError(f"no finish line in {out!r}")


def test_a_replan_says_what_it_assumed_and_keeps_the_course_clock(cli, tmp_path, course, athlete):
    out_path = tmp_path / "replan.json"
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--from-distance-m", 1500,
        "--elapsed-s", 200, "-o", out_path,
    )  # fmt: skip
    assert code == 0, err
    # neither --v0-mps nor --w0-j given: the start state is said, and that it was assumed
    assert (
        "re-plan from 1.50 km after 0:03:20 ridden: 1.0 m/s (assumed; give --v0-mps), "
        "W' 7841 J (a full tank, assumed; give --w0-j)"
    ) in out
    document = json.loads(out_path.read_text())
    total_s = document["total_time_s"]
    # the solution stays relative to the re-plan's start, and records the time ridden
    assert document["start"]["elapsed_s"] == 200.0 and document["time_s"][0] == 0.0
    rows = table_rows(out)
    # the table reads course distance and the clock from the course start: the first whole
    # kilometre after 1.5 km is 2, and the finish is 200 s after the re-plan's own finish
    assert [row[0] for row in rows] == ["2.0", "3.0"]
    assert rows[-1][1] == clock_text(200.0 + total_s)
    low_s, high_s = (200.0 + x for x in document["finish_band_s"])
    assert (
        f"finish {clock_text(200.0 + total_s)} ({clock_text(low_s)}–{clock_text(high_s)} at ±1σ) "
        f"from the course start ({total_s:.1f} s from 1.50 km)"
    ) in out


def test_a_replan_without_the_time_ridden_says_its_clock_starts_there(cli, course, athlete):
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--from-distance-m", 1500,
        "--v0-mps", 8, "--w0-j", 3000,
    )  # fmt: skip
    assert code == 0, err
    assert "re-plan from 1.50 km: 8.0 m/s, W' 3000 J; the clock starts there (give " in out


def test_every_solve_flag_that_changes_the_problem_is_an_api_option() -> None:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    solve_parser = commands.choices["solve"]
    flags = {action.dest for action in solve_parser._actions if action.option_strings}
    exempt = {"help", "json", "output", "course", "athlete"}  # output, or the two inputs
    # how the course file is cleaned: the API's is the course's own (`smoothing_m` on upload)
    exempt.add("smoothing_m")
    assert flags - exempt == set(OPTION_NAMES)


def test_insights_say_where_a_watt_saves_the_most(cli, course, athlete):
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "--insights", "--json")
    assert code == 0, err
    document = json.loads(out)
    insights = document["insights"]
    assert insights["distance_m"] == document["distance_m"][:-1]
    assert len(insights["s_per_kj"]) == len(document["power_w"])
    assert insights["km_start_m"] == [0.0, 1000.0, 2000.0]
    # the 4 % km is ridden at about half the speed of the flat ones: a watt there pushes with
    # about twice the force for about twice as long, so it saves the most time
    flat_before, climb, flat_after = insights["s_per_w"]
    assert climb > 1.5 * max(flat_before, flat_after) > 0.0
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "--insights")
    assert code == 0, err
    assert "where watts matter most (1 W more held over the km saves):" in out
    assert f"\n  {'km 1.0–2.0':<14} {climb:6.2f} s per W\n" in out
    assert f"1 kJ more W' at the start saves {insights['s_per_kj'][0]:.2f} s" in out
    code, out, _ = cli("solve", "--course", course, "--athlete", athlete, "--json")
    assert "insights" not in json.loads(out)
    code, _, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--insights", "--preset", "paper"
    )
    assert code == 2 and "ask for insights with the default or fine preset" in err


def test_compare_gives_each_fig10_figure_under_its_own_label(cli, course, athlete):
    code, out, err = cli("compare", "--course", course, "--athlete", athlete, "--json")
    assert code == 0, err
    document = json.loads(out)
    constant = document["comparisons"]["constant-power"]
    assert constant["labels"] == ["optimal", "constant-power"]
    optimal_w_j, constant_w_j = constant["w_left_j"]
    # the optimum empties the tank; the best constant power finishes with W' left over
    assert optimal_w_j == pytest.approx(document["optimal"]["w_j"][-1], abs=0.5)
    assert optimal_w_j < constant_w_j
    code, out, err = cli("compare", "--course", course, "--athlete", athlete)
    assert code == 0, err
    (line,) = [row for row in out.splitlines() if "constant-power vs optimal" in row]
    cv_optimal, cv_constant = constant["power_cv"]
    vi_optimal, vi_constant = constant["variability_index"]
    assert f"power CV {cv_constant:.3f} vs {cv_optimal:.3f}" in line
    assert f"VI {vi_constant:.3f} vs {vi_optimal:.3f}" in line
    assert f"W' left at the finish {constant_w_j:.0f} vs {optimal_w_j:.0f} J" in line


def test_solve_notes_an_option_with_no_effect_only_when_given(cli, course, athlete):
    # the course is a CSV of distance and elevation: no positions, so no corners; the corner
    # grip given at its default is still asked for, and says it does nothing here
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--lateral-accel-mps2", "4",
        "--trainer-resistance-n", "15.5", "--wind-from-deg", "90",
    )  # fmt: skip
    assert code == 0, err
    assert "note: lateral_accel_mps2 = 4 m/s² has no effect: the course has no positions" in out
    assert "note: trainer_resistance_n = 15.5 N has no effect without trainer = true" in out
    assert "note: wind_from_deg = 90° has no effect: wind_speed_mps is 0" in out
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "--json")
    assert code == 0, err
    assert not any("has no effect" in note for note in json.loads(out)["notes"])
    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--trainer", "--cda-sd-pct", "5",
        "--mass-sd-kg", "2",
    )  # fmt: skip
    assert code == 0, err
    # no air drag on a trainer, so the CdA's uncertainty widens no band; the mass's does
    assert "note: cda_sd_pct = 5 % has no effect on a trainer" in out
    assert "mass_sd_kg" not in out


def test_the_finish_line_gives_the_band_of_the_solution_on_its_clock(
    cli, tmp_path, course, athlete
):
    """The band printed is the document's `finish_band_s` (the rider's default uncertainties:
    CdA 3 %, 1 kg, Crr 10 %), on the course clock for a re-plan; zero uncertainties give none
    wider than the finish."""
    out_path = tmp_path / "band.json"
    code, out, err = cli("solve", "--course", course, "--athlete", athlete, "-o", out_path)
    assert code == 0, err
    document = json.loads(out_path.read_text())
    low, high = document["finish_band_s"]
    assert low < document["total_time_s"] < high
    total = clock_text(document["total_time_s"])
    assert f"finish {total} ({clock_text(low)}–{clock_text(high)} at ±1σ)" in out

    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--from-distance-m", 1500,
        "--elapsed-s", 200, "-o", out_path,
    )  # fmt: skip
    assert code == 0, err
    document = json.loads(out_path.read_text())
    low, high = (200.0 + x for x in document["finish_band_s"])
    assert f"({clock_text(low)}–{clock_text(high)} at ±1σ) from the course start" in out

    code, out, err = cli(
        "solve", "--course", course, "--athlete", athlete, "--cda-sd-pct", 0, "--mass-sd-kg", 0,
        "--crr-sd-pct", 0, "-o", out_path,
    )  # fmt: skip
    assert code == 0, err
    low, high = json.loads(out_path.read_text())["finish_band_s"]
    assert high - low == 0.0
