"""The calibration tests as trainer workouts, against the paper's description (Section IV,
Fig. 4) for the Table II subjects, and read back from each file."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.errors import InputError
from pacinglab.plans.protocols import (
    cp4_w,
    interval_test,
    protocol_erg_text,
    protocol_file,
    protocol_fit_bytes,
    protocol_for,
    protocol_mrc_text,
    protocol_zwo_text,
    ramp_test,
    three_minute_test,
)
from test_plan_formats import read_trainer_file

from conftest import TABLE_II

P_GET_W = {6: 200.0, 9: 180.0, 11: 250.0, 12: 165.0, 14: 180.0, 16: 150.0}
"""Gas exchange thresholds for the tests (Table II gives none): about 0.75·CP."""


@pytest.mark.parametrize("subject", sorted(TABLE_II))
@pytest.mark.parametrize("recovery_min", [2, 6, 15])
def test_each_interval_test_is_the_papers_fig_4(subject, recovery_min):
    cp, awc = TABLE_II[subject]["cp_w"], TABLE_II[subject]["awc_j"]
    p_get = P_GET_W[subject]
    for recovery, rest_w in (("80w", 80.0), ("0.9get", 0.9 * p_get), ("midway", (p_get + cp) / 2)):
        test = interval_test(cp_w=cp, awc_j=awc, p_get_w=p_get, recovery=recovery,
                             recovery_min=recovery_min)  # fmt: skip
        warm, high, rest, all_out, cool = test.steps
        # Section IV: a warm-up of 10 minutes, 2 min at CP4, the recovery, 3 min all-out
        assert [s.duration_s for s in test.steps] == [600.0, 120.0, 60.0 * recovery_min, 180.0,
                                                      300.0]  # fmt: skip
        # CP4 spends the whole AWC in 240 s (Eq. 1): CP + AWC/240; in its 2 min, half of AWC
        assert high.power_w == pytest.approx(cp + awc / 240.0, abs=1e-9)
        assert (high.power_w - cp) * high.duration_s == pytest.approx(awc / 2.0, rel=1e-12)
        assert rest.power_w == pytest.approx(rest_w, abs=1e-9)
        assert rest.power_w < cp  # a recovery: below CP, so AWC comes back (Eq. 4)
        assert all_out.power_w is None and "ALL OUT" in all_out.cue
        assert warm.power_w < p_get  # the warm-up stays in the moderate domain
        assert cool.intensity == "cooldown"


def test_cp4_of_subject_14_is_cp_plus_awc_over_240():
    # 242 W + 7841 J / 240 s = 274.67 W; the paper's printed "AWC/240" is only the 32.67 W above
    assert cp4_w(242.0, 7841.0) == pytest.approx(274.6708, abs=1e-4)


def test_the_interval_test_without_p_get_says_how_to_get_it():
    with pytest.raises(InputError, match=r"need the athlete's P_GET.*ramp test with gas exchange"):
        interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=None)
    with pytest.raises(InputError, match="p_get_w = 250 W is not below cp_w = 242 W"):
        interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=250.0)
    with pytest.raises(InputError, match=r"recovery_min 5 is not one of .* 2, 6, 15 min"):
        interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=180.0, recovery_min=5)
    with pytest.raises(InputError, match="recovery 'easy' is not one of"):
        interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=180.0, recovery="easy")
    with pytest.raises(
        InputError, match="no protocol 'vo2'; the protocols are 3mt, interval, ramp"
    ):
        protocol_for("vo2", cp_w=242.0, awc_j=7841.0)


def test_the_3mt_is_a_10_minute_warm_up_then_180_s_all_out():
    test = three_minute_test(cp_w=242.0, awc_j=7841.0)
    assert [(s.duration_s, s.power_w) for s in test.steps[:2]] == [(600.0, 121.0), (180.0, None)]
    # ERG and MRC hold the all-out at the mean of a 3MT that spends AWC: 242 + 7841/180 W
    assert test.steps[1].erg_power_w == pytest.approx(285.561, abs=1e-3)


def test_the_ramp_rises_25_w_a_minute_from_100_w_to_1_6_cp():
    test = ramp_test(cp_w=242.0)
    baseline, *ramp = test.steps
    assert (baseline.duration_s, baseline.power_w) == (180.0, 100.0)
    # 125, 150, ... 375 W: the last step at or below 1.6 × 242 = 387.2 W
    np.testing.assert_array_equal([s.power_w for s in ramp], np.arange(125.0, 376.0, 25.0))
    assert {s.duration_s for s in ramp} == {60.0}
    assert test.total_s == 180.0 + 11 * 60.0
    # a CP of 60 W (1.6·CP = 96 W) still gets 8 steps, 125 to 300 W
    assert [s.power_w for s in ramp_test(cp_w=60.0).steps[1:]] == list(
        np.arange(125.0, 301.0, 25.0)
    )


def decoded(data: bytes) -> dict:
    decoder = Decoder(Stream.from_byte_array(bytearray(data)))
    assert decoder.is_fit() and decoder.check_integrity()
    messages, errors = Decoder(Stream.from_byte_array(bytearray(data))).read()
    assert errors == []
    return messages


@pytest.fixture
def interval():
    return interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=180.0, recovery="midway",
                         recovery_min=6)  # fmt: skip


def test_the_fit_workout_has_timed_steps_in_watts_and_an_open_all_out(interval):
    messages = decoded(protocol_fit_bytes(interval))
    assert messages["workout_mesgs"][0]["num_valid_steps"] == 5
    assert "FTP = CP = 242 W" in messages["workout_mesgs"][0]["wkt_description"]
    steps = messages["workout_step_mesgs"]
    assert [s["duration_type"] for s in steps] == ["time"] * 5
    assert [s["duration_time"] for s in steps] == [600.0, 120.0, 360.0, 180.0, 300.0]
    assert [s["target_type"] for s in steps] == ["power", "power", "power", "open", "power"]
    # CP4 274.67 W ± 3 % (8.24 W): 266.43–282.91 W, whole watts + 1000
    assert steps[1]["custom_target_power_low"] == 1000 + 266
    assert steps[1]["custom_target_power_high"] == 1000 + 283
    # midway between 180 and 242 W: 211 W ± 6.33 W
    assert steps[2]["custom_target_power_low"] == 1000 + 205
    assert steps[2]["intensity"] == "recovery"
    assert steps[3]["notes"].startswith("ALL OUT for 3 min")


def test_the_trainer_files_hold_each_step_for_its_time(interval):
    erg = read_trainer_file(protocol_erg_text(interval))
    minutes = np.array([0.0, 10.0, 12.0, 18.0, 21.0, 26.0])
    np.testing.assert_allclose(erg["rows"][0::2, 0], minutes[:-1], atol=5e-5)
    np.testing.assert_allclose(erg["rows"][1::2, 0], minutes[1:], atol=5e-5)
    watts = [121.0, 242.0 + 7841.0 / 240.0, 211.0, 242.0 + 7841.0 / 180.0, 80.0]
    np.testing.assert_allclose(erg["rows"][0::2, 1], watts, atol=0.05)
    mrc = read_trainer_file(protocol_mrc_text(interval))
    assert mrc["header"]["FTP"] == "242" and "FTP = CP = 242 W" in mrc["header"]["DESCRIPTION"]
    np.testing.assert_allclose(mrc["rows"][0::2, 1] * 2.42, watts, atol=0.0122)
    assert "level or slope mode" in erg["texts"][3][1]


def test_the_zwo_has_a_free_ride_for_the_all_out(interval):
    root = ET.fromstring(protocol_zwo_text(interval))
    assert "FTP = CP = 242 W" in root.findtext("description")
    steps = list(root.find("workout"))
    assert [s.tag for s in steps] == ["SteadyState"] * 3 + ["FreeRide", "SteadyState"]
    assert [float(s.get("Duration")) for s in steps] == [600.0, 120.0, 360.0, 180.0, 300.0]
    assert float(steps[1].get("Power")) * 242.0 == pytest.approx(274.67, abs=0.5e-4 * 242 + 0.01)


def test_an_unknown_format_is_refused_by_name(interval):
    with pytest.raises(InputError, match="no protocol format 'pdf'; the formats are fit, zwo"):
        protocol_file(interval, "pdf")
