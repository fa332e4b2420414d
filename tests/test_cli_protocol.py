"""`pacinglab protocol`: the calibration tests written for an athlete, and the interval test's
refusal without P_GET."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from pacinglab.athlete_profile import load_athlete

from support.subjects import TABLE_II


@pytest.fixture
def athlete_with_get(cli, tmp_path):
    path = tmp_path / "athlete.json"
    values = TABLE_II[14]
    code, _, err = cli(
        "athlete", "init", "-o", path, "--cp-w", values["cp_w"], "--awc-j", values["awc_j"],
        "--p-get-w", 180,
    )  # fmt: skip
    assert code == 0, err
    return path


def test_athlete_init_takes_p_get_w(athlete_with_get):
    assert load_athlete(athlete_with_get).p_get_w == 180.0


def test_an_interval_test_as_a_zwift_workout(cli, athlete_with_get, tmp_path):
    out = tmp_path / "interval.zwo"
    code, stdout, err = cli(
        "protocol", "interval", "--athlete", athlete_with_get, "--recovery", "0.9get",
        "--recovery-min", "15", "--format", "zwo", "-o", out,
    )  # fmt: skip
    assert code == 0, err
    steps = list(ET.parse(out).getroot().find("workout"))
    # 10 min warm-up, 2 min at CP4, 15 min at 0.9 × 180 = 162 W, 3 min all-out, cool-down
    assert [float(s.get("Duration")) for s in steps] == [600.0, 120.0, 900.0, 180.0, 300.0]
    assert float(steps[2].get("Power")) * 242.0 == pytest.approx(162.0, abs=0.5e-4 * 242)
    assert "interval test" in stdout.lower() and "FTP = CP = 242 W" in stdout
    assert "one of nine interval tests" in stdout


@pytest.mark.parametrize(
    ("name", "fmt", "minutes"),
    [
        ("3mt", "fit", 18.0),  # 10 min warm-up + 3 min all-out + 5 min cool-down
        ("3mt", "zwo", 18.0),
        ("ramp", "fit", 19.0),  # 3 min + 11 steps of 1 min to 375 W + 5 min, and the open step
        ("ramp", "zwo", 19.0),
        ("ramp", "erg", 23.0),  # 3 min + 15 steps of 1 min to 475 W (2·CP = 484 W) + 5 min
        ("ramp", "mrc", 23.0),
    ],
)
def test_the_3mt_and_the_ramp_in_their_formats(cli, athlete_with_get, tmp_path, name, fmt, minutes):
    out = tmp_path / f"{name}.{fmt}"
    code, stdout, err = cli("protocol", name, "--athlete", athlete_with_get, "--format", fmt,
                            "-o", out)  # fmt: skip
    assert code == 0, err
    assert f"{minutes:.1f} min ({fmt})" in stdout
    assert out.stat().st_size > 0


@pytest.mark.parametrize("name", ["3mt", "interval"])
@pytest.mark.parametrize("fmt", ["erg", "mrc"])
def test_an_all_out_effort_is_refused_in_erg_and_mrc(cli, athlete_with_get, tmp_path, name, fmt):
    out = tmp_path / f"{name}.{fmt}"
    code, stdout, err = cli("protocol", name, "--athlete", athlete_with_get, "--format", fmt,
                            "-o", out)  # fmt: skip
    assert code == 2 and stdout == ""
    assert err.count("\n") == 1  # one line
    assert err.startswith(f"pacinglab: the {name} protocol cannot be written as {fmt}: ERG and")
    assert "ask for the fit or zwo format, whose all-out step is open" in err
    assert "in the trainer's level or slope mode" in err and "about 242 W (CP)" in err
    assert not out.exists()


def test_the_interval_test_without_p_get_says_how_to_get_it(cli, tmp_path):
    path = tmp_path / "athlete.json"
    path.write_text(json.dumps({"cp_w": 242.0, "awc_j": 7841.0}))
    code, _, err = cli("protocol", "interval", "--athlete", path, "--recovery", "midway",
                       "--format", "fit", "-o", tmp_path / "i.fit")  # fmt: skip
    assert code == 2
    assert "need the athlete's P_GET" in err and "--p-get-w" in err
    assert not (tmp_path / "i.fit").exists()
    # the 80 W recovery needs none: 10 + 2 + 2 + 3 + 5 min
    code, stdout, err = cli("protocol", "interval", "--athlete", path, "--format", "fit",
                            "-o", tmp_path / "i.fit")  # fmt: skip
    assert code == 0, err
    assert "22.0 min (fit)" in stdout and "warning" not in stdout.lower()


def test_a_recovery_that_refills_the_tank_is_a_warning(cli, tmp_path):
    """Table II subject 14 at 80 W for 15 min: P_adj = 0.0772 × 80 + 222.5 = 228.676 W,
    (242 − 228.676) × 900 s = 11 991.6 J refilled against the 7841/2 = 3920.5 J spent at CP4
    (test_plan_protocols has the whole hand calculation)."""
    path = tmp_path / "athlete.json"
    path.write_text(json.dumps(TABLE_II[14]))
    out = tmp_path / "interval.zwo"
    code, stdout, err = cli("protocol", "interval", "--athlete", path, "--recovery-min", "15",
                            "--format", "zwo", "-o", out, "--json")  # fmt: skip
    assert code == 0, err
    warning = json.loads(stdout)["notes"][0]
    assert warning.startswith("Warning: on the athlete's recovery model")
    assert "refills 12.0 kJ against the 3.9 kJ spent at CP4, full after 4.9 min" in warning
    assert warning in ET.parse(out).getroot().findtext("description")
    code, stdout, err = cli("protocol", "interval", "--athlete", path, "--recovery-min", "2",
                            "--format", "zwo", "-o", out)  # fmt: skip
    assert code == 0 and "Warning" not in stdout  # 13.324 W × 120 s = 1.6 kJ < 3.9 kJ


def test_an_unknown_protocol_or_format_is_a_usage_error(cli, athlete_with_get, tmp_path):
    code, _, err = cli("protocol", "vo2max", "--athlete", athlete_with_get, "--format", "fit",
                       "-o", tmp_path / "x")  # fmt: skip
    assert code == 2 and "invalid choice: 'vo2max'" in err
    code, _, err = cli("protocol", "3mt", "--athlete", athlete_with_get, "--format", "pdf",
                       "-o", tmp_path / "x")  # fmt: skip
    assert code == 2 and "invalid choice: 'pdf'" in err


def test_the_cli_names_the_protocols_and_formats_of_the_core():
    from pacinglab.cli import protocol as cli_protocol
    from pacinglab.plans import lab_workouts as protocols

    assert cli_protocol.PROTOCOL_NAMES == protocols.PROTOCOL_NAMES
    assert cli_protocol.PROTOCOL_FORMATS == protocols.PROTOCOL_FORMATS
    assert cli_protocol.RECOVERY_POWERS == protocols.RECOVERY_POWERS
    assert cli_protocol.RECOVERY_MINUTES == protocols.RECOVERY_MINUTES


def test_protocol_json_says_what_it_wrote(cli, athlete_with_get, tmp_path):
    out = tmp_path / "interval.zwo"
    code, stdout, err = cli(
        "protocol", "interval", "--athlete", athlete_with_get, "--format", "zwo", "-o", out,
        "--json",
    )  # fmt: skip
    assert code == 0, err
    report = json.loads(stdout)
    # 10 min warm-up, 2 min at CP4, 2 min at 80 W, 3 min all-out, 5 min cool-down: 22 min
    assert (report["output"], report["protocol"], report["format"]) == (str(out), "interval", "zwo")
    assert (report["steps"], report["total_s"]) == (5, 22 * 60)
    assert report["critical_power_w"] == 242.0
    assert "FTP = CP = 242 W" in report["notes"][-1]
    assert out.stat().st_size > 0
