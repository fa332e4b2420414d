"""What-ifs in one call: the parsing of KEY=CHANGE, each row against a separate solve, the
uniform headwind, and `pacinglab whatif` end to end."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pacinglab.athlete_profile import parse_athlete
from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.dynamics import section_forces
from pacinglab.physics.parameters import Conditions, Rider
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.sensitivity import (
    DEFAULT_CHANGES,
    WHAT_IF_KEYS,
    WhatIfRow,
    WhatIfTable,
    changed_problem,
    parse_change,
    resolution_s,
    what_if,
)
from pacinglab.solver.solve import solve

from support.subjects import TABLE_II

DP_ACCURACY = 1e-3  # the solver's own accuracy, 0.1 % of the time (dp.STEADY_TOLERANCE)


@pytest.fixture(scope="module")
def request_() -> SolveRequest:
    """2 km (25 m sections, no headings): 1 km flat, then 1 km at 3 %; subject 14 at 62 kg."""
    distance = np.arange(81) * 25.0
    course = Course(distance, 0.03 * np.clip(distance - 1000.0, 0.0, None))
    athlete = parse_athlete({**TABLE_II[14], "mass_kg": 62.0})
    return SolveRequest.from_options(course, athlete, {}).validate()


def test_a_change_is_a_percentage_or_a_step_in_the_keys_unit() -> None:
    for spec in ("cda_m2=-2%", " cda_m2 = -2 % "):
        change = parse_change(spec)
        assert (change.parameter, change.amount, change.relative) == ("cda_m2", -0.02, True)
    assert change.applied_to(0.32) == pytest.approx(0.3136, rel=1e-12)
    step = parse_change("mass_kg=-1")
    assert (step.amount, step.relative, step.applied_to(62.0)) == (-1.0, False, 61.0)
    assert parse_change("headwind_mps=+1.5").applied_to(0.0) == 1.5
    # the default table: ±2 % of six athlete numbers and ±1 m/s of headwind, 14 rows
    assert len(DEFAULT_CHANGES) == 14
    assert {parse_change(spec).parameter for spec in DEFAULT_CHANGES} == {
        "cda_m2", "mass_kg", "cp_w", "awc_j", "crr", "air_density_kg_m3", "headwind_mps"
    }  # fmt: skip


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("cda=-2%", "unknown key 'cda'; the keys are"),
        ("cda_m2", "'cda_m2' is not KEY=CHANGE; the keys are"),
        ("cda_m2=minus2", "a change is a percentage such as -2%"),
        ("cda_m2=0%", "changes nothing"),
    ],
)
def test_a_bad_change_is_refused_naming_the_keys_or_the_forms(spec, words) -> None:
    with pytest.raises(InputError, match=words) as raised:
        parse_change(spec)
    if "keys" in words:
        assert "cda_m2, crr" in str(raised.value) and "headwind_mps" in str(raised.value)
        assert "p_get_w" not in str(raised.value)  # it sets test protocols, not the plan
    assert "p_get_w" not in WHAT_IF_KEYS


def test_mass_kg_is_the_riders_mass_and_values_out_of_range_are_refused(request_) -> None:
    changed, _, value = changed_problem(request_, parse_change("mass_kg=-2%"))
    assert value == pytest.approx(62.0 * 0.98, rel=1e-12)
    assert changed.rider.total_mass_kg == pytest.approx(value + 8.0, rel=1e-12)  # + the bike's 8 kg
    with pytest.raises(InputError, match=r"cda_m2 = 1\.32 is outside 0\.1–1\.0 m²"):
        changed_problem(request_, parse_change("cda_m2=+1"))
    with pytest.raises(InputError, match="give a step in m/s such as \\+1"):
        changed_problem(request_, parse_change("headwind_mps=+5%"))


def test_the_headwind_is_uniform_along_the_road_with_or_without_headings() -> None:
    rider = Rider(total_mass_kg=70.0, cda_m2=0.3, crr=0.004)
    plain = Course(np.arange(5) * 100.0, np.zeros(5))
    forces = section_forces(plain, rider, Conditions(headwind_mps=2.0))
    np.testing.assert_array_equal(forces.headwind_mps, 2.0)
    # with headings, on top of the day's wind resolved along them: a 3 m/s wind from the north
    # is a 3 m/s headwind going north (0°) and a 3 m/s tailwind going south (180°)
    turning = dataclasses.replace(plain, heading_deg=np.array([0.0, 0.0, 180.0, 180.0]))
    both = Conditions(wind_speed_mps=3.0, wind_from_deg=0.0, headwind_mps=1.0)
    np.testing.assert_allclose(section_forces(turning, rider, both).headwind_mps,
                               [4.0, 4.0, -2.0, -2.0], atol=1e-12)  # fmt: skip


def test_each_row_agrees_with_a_separate_solve_of_the_changed_problem(request_) -> None:
    changes = ("cda_m2=-2%", "air_density_kg_m3=-2%", "cp_w=+2%", "headwind_mps=+1")
    table = what_if(request_, changes)
    base = request_.solve()
    assert table.base_time_s == base.total_time_s
    for spec, row in zip(changes, table.rows, strict=True):
        changed, conditions, value = changed_problem(request_, parse_change(spec))
        alone = solve(request_.course, changed.rider, changed.physiology, conditions=conditions)
        assert row.total_time_s == pytest.approx(alone.total_time_s, rel=DP_ACCURACY), spec
        assert row.delta_s == pytest.approx(row.total_time_s - base.total_time_s, abs=1e-9)
        assert row.value == value
    cda, density, cp, wind = table.rows
    # less drag, more power: faster; a headwind: slower
    assert cda.delta_s < 0 and cp.delta_s < 0 and wind.delta_s > 0
    # drag is ½ρ·CdA·v²: 2 % less density is 2 % less CdA, the same problem to the last bit
    # of the DP (the product rounds differently in the last place at most)
    assert density.total_time_s == pytest.approx(cda.total_time_s, abs=1e-6)


def test_whatif_cli_prints_json_rows(cli, tmp_path, athlete) -> None:
    path = tmp_path / "course.csv"
    rows = ["distance_m,elevation_m"] + [f"{d},{0.02 * d:.2f}" for d in range(0, 1501, 25)]
    path.write_text("\n".join(rows) + "\n")
    code, out, err = cli("whatif", "--course", path, "--athlete", athlete,
                         "--vary", "mass_kg=-1", "--vary", "cda_m2=-2%", "--json")  # fmt: skip
    assert code == 0, err
    document = json.loads(out)
    assert set(document) >= {"base_time_s", "rows"}
    mass, cda = document["rows"]
    assert set(mass) == {"parameter", "change", "value", "total_time_s", "delta_s"}
    assert (mass["parameter"], mass["change"], mass["value"]) == ("mass_kg", "-1", 61.0)
    assert mass["delta_s"] < 0  # a kilogram less is faster up a 2 % grade
    assert cda["delta_s"] == pytest.approx(cda["total_time_s"] - document["base_time_s"])
    code, out, err = cli("whatif", "--course", path, "--athlete", athlete,
                         "--vary", "mass_kg=-1")  # fmt: skip
    assert code == 0, err
    assert "−1 kg of mass_kg is worth" in out and "s here" in out


def test_whatif_cli_refuses_a_bad_key_with_exit_2(cli, tmp_path, athlete) -> None:
    code, _, err = cli("whatif", "--course", tmp_path / "absent.csv", "--athlete", athlete,
                         "--vary", "weight=-1")  # fmt: skip
    assert code == 2
    assert "unknown key 'weight'; the keys are cp_w, awc_j" in err and "headwind_mps" in err


def test_opposite_changes_lopsided_beyond_the_resolution_say_so() -> None:
    """CP −2 % → +29.7 s but +2 % → −55.8 s (seen on a Tour course): 26.1 s apart from mirror
    images, beyond a resolution of 5.6 s, is noted naming both and the resolution; cda ±5 %
    at +13.1/−13.4 s (0.3 s apart) is a slope and says nothing."""
    rows = (
        WhatIfRow("cp_w", "-2%", 237.16, 2793.7, 29.7),
        WhatIfRow("cp_w", "+2%", 246.84, 2708.2, -55.8),
        WhatIfRow("cda_m2", "-5%", 0.285, 2750.6, -13.4),
        WhatIfRow("cda_m2", "+5%", 0.315, 2777.1, 13.1),
    )
    table = WhatIfTable(2764.0, rows, 5.0, 20.0, resolution_s=5.6)
    (note,) = table.notes()
    assert note.startswith("cp_w=-2% and cp_w=+2% are lopsided (+29.7 s, -55.8 s: 26.1 s apart")
    assert "resolution of 5.6 s" in note
    assert table.to_dict()["notes"] == [note]
    assert dataclasses.replace(table, resolution_s=30.0).notes() == []


def test_the_resolution_is_the_dp_against_its_replay_and_the_stated_accuracy() -> None:
    """|dp_time_s − total_time_s| + 0.2 % of the finish: 2 s + 5.52 s for a 2760 s finish."""

    class Solved:
        dp_time_s, total_time_s = 2758.0, 2760.0

    assert resolution_s(Solved()) == pytest.approx(2.0 + 0.002 * 2760.0)
