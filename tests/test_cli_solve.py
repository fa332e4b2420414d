"""`pacinglab solve` and `pacinglab compare` end to end."""

import json

import numpy as np
import pytest

from pacinglab.text import clock_text

from writers import write_gpx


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
        (["--w0-j", "90000"], "between 0 and AWC (7841.0 J)"),
        (["--from-distance-m", "5000"], "not on the course"),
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
