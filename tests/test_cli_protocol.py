"""`pacinglab protocol`: the calibration tests written for an athlete, and the interval test's
refusal without P_GET."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from pacinglab.athlete import load_athlete

from conftest import TABLE_II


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


@pytest.mark.parametrize("fmt", ["fit", "zwo", "erg", "mrc"])
@pytest.mark.parametrize("name", ["3mt", "ramp"])
def test_the_3mt_and_the_ramp_in_every_format(cli, athlete_with_get, tmp_path, name, fmt):
    out = tmp_path / f"{name}.{fmt}"
    code, stdout, err = cli("protocol", name, "--athlete", athlete_with_get, "--format", fmt,
                            "-o", out)  # fmt: skip
    assert code == 0, err
    minutes = {"3mt": 18.0, "ramp": 14.0}[name]  # 10 + 3 + 5; 3 + 11 steps of 1 min
    assert f"{minutes:.1f} min ({fmt})" in stdout
    assert out.stat().st_size > 0


def test_the_interval_test_without_p_get_says_how_to_get_it(cli, tmp_path):
    path = tmp_path / "athlete.json"
    path.write_text(json.dumps(TABLE_II[14]))
    code, _, err = cli("protocol", "interval", "--athlete", path, "--format", "erg",
                       "-o", tmp_path / "i.erg")  # fmt: skip
    assert code == 2
    assert "they need the athlete's P_GET" in err and "--p-get-w" in err
    assert not (tmp_path / "i.erg").exists()


def test_an_unknown_protocol_or_format_is_a_usage_error(cli, athlete_with_get, tmp_path):
    code, _, err = cli("protocol", "vo2max", "--athlete", athlete_with_get, "--format", "fit",
                       "-o", tmp_path / "x")  # fmt: skip
    assert code == 2 and "invalid choice: 'vo2max'" in err
    code, _, err = cli("protocol", "3mt", "--athlete", athlete_with_get, "--format", "pdf",
                       "-o", tmp_path / "x")  # fmt: skip
    assert code == 2 and "invalid choice: 'pdf'" in err


def test_the_cli_names_the_protocols_and_formats_of_the_core():
    from pacinglab.cli import protocol as cli_protocol
    from pacinglab.plans import protocols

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
