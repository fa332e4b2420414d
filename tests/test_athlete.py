"""The athlete file: ranges by name, defaults from the paper, atomic writes."""

import json

import pytest

from pacinglab.athlete_profile import (
    AthleteProfile,
    load_athlete,
    parse_athlete,
    save_athlete,
    update_athlete,
)
from pacinglab.errors import InputError

from support.subjects import TABLE_II


@pytest.mark.parametrize("subject", sorted(TABLE_II))
def test_every_table_ii_subject_is_a_valid_athlete(subject):
    profile = parse_athlete(TABLE_II[subject])
    assert profile.cp_w == TABLE_II[subject]["cp_w"]
    # defaults stated in the paper: 100 % drivetrain efficiency (Section V), constant air density
    assert profile.drivetrain_efficiency == 1.0
    assert profile.air_density_kg_m3 == 1.225


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ({"cp_w": -5, "awc_j": 7841}, "cp_w = -5 is outside 50–700 W"),
        ({"cp_w": 242, "awc_j": 7_000_000}, "awc_j = 7e+06 is outside 500–60000 J"),
        ({"cp_w": 242, "awc_j": 7841, "cda_m2": 3.2}, "did you mean 0.32?"),
        ({"cp_w": 242, "awc_j": 7.841}, "7.841 kJ = 7841 J?"),
        ({"cp_w": 242}, "awc_j is missing"),
        ({"cp": 242, "awc_j": 7841}, "unknown key 'cp'; did you mean cp_w?"),
        ({"cp_w": "fast", "awc_j": 7841}, "cp_w = 'fast' is not a number"),
        ({"cp_w": 242, "awc_j": 7841, "recovery_a": 0.08}, "give both or neither"),
        (
            {"cp_w": 242, "awc_j": 7841, "recovery_a": 0.08, "recovery_b_w": 250},
            "could never recover",
        ),
        (
            {"cp_w": 242, "awc_j": 7841, "p_get_w": 242},
            "p_get_w = 242 W is not below cp_w = 242 W: the gas exchange threshold lies below",
        ),
        ({"cp_w": 242, "awc_j": 7841, "p_get_w": 5}, "p_get_w = 5 is outside 30–700 W"),
        ([1, 2], "must be a JSON object"),
    ],
)
def test_bad_values_are_refused_by_name(values, expected):
    with pytest.raises(InputError, match=expected.replace("?", r"\?").replace("+", r"\+")):
        parse_athlete(values)


def test_load_reports_bad_json_with_its_position(tmp_path):
    path = tmp_path / "athlete.json"
    path.write_text('{"cp_w": 242,\n "awc_j": }')
    with pytest.raises(InputError, match=r"not valid JSON .* line 2"):
        load_athlete(path)


def test_save_then_load_round_trips_and_update_merges(tmp_path):
    path = tmp_path / "athlete.json"
    save_athlete(AthleteProfile(cp_w=242, awc_j=7841, mass_kg=62), path)
    assert load_athlete(path).mass_kg == 62
    profile = update_athlete(path, recovery_a=0.0772, recovery_b_w=222.5)
    assert (profile.mass_kg, profile.recovery_b_w) == (62, 222.5)
    assert json.loads(path.read_text())["recovery_a"] == 0.0772
    assert [p.name for p in tmp_path.iterdir()] == ["athlete.json"]  # no temporary file left


def test_a_refused_update_leaves_the_file_as_it_was(tmp_path):
    path = tmp_path / "athlete.json"
    save_athlete(AthleteProfile(cp_w=242, awc_j=7841), path)
    before = path.read_bytes()
    with pytest.raises(InputError, match="alpha_per_s = 5 is outside"):
        update_athlete(path, alpha_per_s=5.0)
    assert path.read_bytes() == before
