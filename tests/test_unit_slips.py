"""The usual unit slips in athlete files and options are named with the value they meant."""

from __future__ import annotations

import json

import pytest

from pacinglab.athlete_profile import ATHLETE_KEYS, parse_athlete
from pacinglab.errors import InputError
from pacinglab.ranges import check_range, range_message

from support.subjects import TABLE_II


@pytest.mark.parametrize(
    ("name", "value", "expected"),
    [
        # AWC typed in kJ (Table II gives 7.8–22 kJ): 20 kJ is 20000 J, not the 2000 J of a
        # misplaced decimal point
        ("awc_j", 20.0, "awc_j = 20 is outside 500–60000 J; 20 kJ = 20000 J?"),
        # a rider's mass in pounds: 154 lb × 0.45359237 kg/lb = 69.85 kg
        ("mass_kg", 154.0, "mass_kg = 154 is outside 30–150 kg; 154 lb = 69.9 kg?"),
        # a start speed in km/h: 80 / 3.6 = 22.22 m/s
        ("v0_mps", 80.0, "v0_mps = 80 is outside 0.1–30.0 m/s; 80 km/h = 22.2 m/s?"),
        # no other unit fits: the decimal point is the slip
        ("cda_m2", 3.2, "cda_m2 = 3.2 is outside 0.1–1.0 m²; did you mean 0.32?"),
        ("cp_w", 2420.0, "cp_w = 2420 is outside 50–700 W; did you mean 242?"),
    ],
)
def test_the_slip_is_named_with_the_value_meant(name: str, value: float, expected: str) -> None:
    assert range_message(name, value) == expected


def test_an_athlete_file_in_kilojoules_and_pounds_is_refused_with_the_conversion() -> None:
    with pytest.raises(InputError, match=r"awc_j = 20 is outside 500–60000 J; 20 kJ = 20000 J\?"):
        parse_athlete({"cp_w": 242, "awc_j": 20})
    with pytest.raises(InputError, match=r"154 lb = 69\.9 kg\?"):
        parse_athlete({"cp_w": 242, "awc_j": 7841, "mass_kg": 154})
    with pytest.raises(InputError, match=r"80 km/h = 22\.2 m/s\?"):
        check_range("v0_mps", 80.0)


def test_unknown_keys_list_the_known_ones_in_the_file_order() -> None:
    with pytest.raises(InputError) as refused:
        parse_athlete({"cp_w": 242, "awc_j": 7841, "weight_kg": 62})
    known = ", ".join(ATHLETE_KEYS)
    assert known.startswith(
        "name, cp_w, awc_j, alpha_per_s, recovery_a, recovery_b_w, p_get_w, mass_kg"
    )
    assert str(refused.value).endswith(f"(known keys: {known})")


def test_solve_with_a_start_speed_in_km_per_h_exits_2_with_the_conversion(cli, tmp_path) -> None:
    course = tmp_path / "flat.csv"
    course.write_text("distance_m,elevation_m\n0,100\n1000,100\n2000,100\n")
    athlete = tmp_path / "athlete.json"
    athlete.write_text(json.dumps(TABLE_II[14]))
    code, _, err = cli("solve", "--course", course, "--athlete", athlete, "--v0-mps", 80)
    assert code == 2
    assert "80 km/h = 22.2 m/s?" in err, err
