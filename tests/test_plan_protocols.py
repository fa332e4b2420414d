"""The calibration tests as trainer workouts, against the paper's description (Section IV,
Fig. 4) for the Table II subjects, and read back from each file."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.errors import FieldError, InputError
from pacinglab.plans.lab_workouts import (
    cp4_w,
    interval_refill,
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

from support.readers import read_trainer_file
from support.subjects import TABLE_II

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
    for recovery in ("0.9get", "midway"):
        with pytest.raises(
            FieldError, match=r"need the athlete's P_GET.*ramp test with gas exchange"
        ) as refused:
            interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=None, recovery=recovery)
        assert refused.value.loc == ("p_get_w",) and "80w) needs none" in str(refused.value)
    # the 80 W recovery (the CompuTrainer's lowest) needs no P_GET
    rest = interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=None, recovery="80w").steps[2]
    assert (rest.power_w, rest.duration_s) == (80.0, 120.0)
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
    # the all-out's resistance: about CP (242 W) at the preferred cadence, as in [59]
    assert "in a gear that gives about 242 W (CP) at your preferred cadence" in test.steps[1].cue


def test_the_ramp_rises_25_w_a_minute_from_100_w_to_1_6_cp():
    test = ramp_test(cp_w=242.0)
    baseline, *ramp, to_exhaustion, cool = test.steps
    assert (baseline.duration_s, baseline.power_w) == (180.0, 100.0)
    # 125, 150, ... 375 W: the last step at or below 1.6 × 242 = 387.2 W
    np.testing.assert_array_equal([s.power_w for s in ramp], np.arange(125.0, 376.0, 25.0))
    assert {s.duration_s for s in ramp} == {60.0}
    # then open: no length, no target, until the rider presses lap; then the cool-down
    assert (to_exhaustion.duration_s, to_exhaustion.power_w) == (None, None)
    assert (cool.intensity, cool.duration_s, cool.power_w) == ("cooldown", 300.0, 80.0)
    assert test.total_s == 180.0 + 11 * 60.0 + 300.0
    # a CP of 60 W (1.6·CP = 96 W) still gets 8 steps, 125 to 300 W
    assert [s.power_w for s in ramp_test(cp_w=60.0).steps[1:-2]] == list(
        np.arange(125.0, 301.0, 25.0)
    )


def test_the_trainer_ramp_continues_to_2_cp():
    test = ramp_test(cp_w=242.0)
    _, *ramp, cool = test.steps_for("erg")
    # 125, 150, ... 475 W: the last step at or below 2 × 242 = 484 W, each a 1-min step
    np.testing.assert_array_equal([s.power_w for s in ramp], np.arange(125.0, 476.0, 25.0))
    assert all(s.cue.endswith("stop when you can no longer hold the target") for s in ramp)
    assert test.total_s_for("mrc") == 180.0 + 15 * 60.0 + 300.0 and cool.intensity == "cooldown"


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
    description = messages["workout_mesgs"][0]["wkt_description"]
    # 10 + 2 + 6 + 3 + 5 min, then the all-out's resistance
    assert description.startswith("26.0 min. 3MT resistance of [59]")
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
    assert "level or slope mode, not ERG" in steps[3]["notes"]


@pytest.mark.parametrize(
    ("name", "recovery", "recovery_min", "shown"),
    [
        ("3mt", "80w", 2, "3-min all-out"),
        ("ramp", "80w", 2, "Ramp 25W/min"),
        ("interval", "80w", 2, "Int 80W 2min"),
        # 0.9 × P_GET 180 W = 162 W; midway between 180 W and CP 242 W = 211 W
        ("interval", "0.9get", 6, "Int 162W 6min"),
        ("interval", "midway", 15, "Int 211W 15min"),
    ],
)
def test_a_head_unit_shows_the_whole_workout_name_and_step_names(
    name, recovery, recovery_min, shown
):
    test = protocol_for(name, cp_w=242.0, awc_j=7841.0, p_get_w=180.0, recovery=recovery,
                        recovery_min=recovery_min)  # fmt: skip
    messages = decoded(protocol_fit_bytes(test))
    # an Edge shows 15 characters: the name says which test, and which recovery, uncut
    assert messages["workout_mesgs"][0]["wkt_name"] == shown and len(shown) <= 15
    step_names = [step["wkt_step_name"] for step in messages["workout_step_mesgs"]]
    assert step_names == [step.name for step in test.steps]
    assert max(len(step) for step in step_names) <= 15


def test_the_nine_interval_tests_have_nine_names_on_a_head_unit():
    tests = [
        interval_test(
            cp_w=242.0, awc_j=7841.0, p_get_w=180.0, recovery=recovery, recovery_min=minutes
        )
        for recovery in ("80w", "0.9get", "midway")
        for minutes in (2, 6, 15)
    ]
    # three recovery powers (80, 162, 211 W) by three durations: a rider picks the one to ride
    assert len({test.head_unit_title for test in tests}) == 9


def test_the_3mt_files_state_the_resistance_of_its_authors():
    test = three_minute_test(cp_w=242.0, awc_j=7841.0)
    messages = decoded(protocol_fit_bytes(test))
    description = messages["workout_mesgs"][0]["wkt_description"]
    # the whole note survives the FIT string's 254 bytes
    assert description == test.description("fit") and len(description.encode()) <= 254
    for words in ("[59] (Vanhatalo, Doust & Burnley 2007): linear mode", "50 % of GET-to-peak",
                  "level or slope mode in a gear giving about 242 W"):  # fmt: skip
        assert words in description
    step = messages["workout_step_mesgs"][1]
    assert (step["target_type"], step["duration_time"]) == ("open", 180.0)
    root = ET.fromstring(protocol_zwo_text(test))
    assert "linear mode, power = L x rpm^2" in root.findtext("description")
    free = root.find("workout")[1]
    assert (free.tag, free.get("Duration")) == ("FreeRide", "180")
    assert "about 242 W (CP) at your preferred cadence" in free.find("textevent").get("message")


@pytest.mark.parametrize("fmt", ["erg", "mrc"])
def test_erg_and_mrc_refuse_an_all_out_effort(interval, fmt):
    for protocol in (three_minute_test(cp_w=242.0, awc_j=7841.0), interval):
        with pytest.raises(FieldError) as refused:
            protocol_file(protocol, fmt)
        message = str(refused.value)
        assert refused.value.loc == ("format",) and "\n" not in message
        assert message.startswith(f"the {protocol.name} protocol cannot be written as {fmt}")
        assert "ERG and MRC files set the trainer's power" in message
        assert "ask for the fit or zwo format, whose all-out step is open" in message
        # the warm-up at 0.5·CP = 121 W, then about CP at the preferred cadence
        assert "level or slope mode: after the steps before it (the warm-up at 121 W)" in message
        assert "a gear that gives about 242 W (CP) at your preferred cadence" in message


def test_the_ramp_ends_open_in_fit_and_zwo_and_at_2_cp_in_erg_and_mrc():
    test = ramp_test(cp_w=242.0)
    steps = decoded(protocol_fit_bytes(test))["workout_step_mesgs"]
    # baseline, 11 steps to 375 W, to exhaustion (open, lap button), cool-down
    assert len(steps) == 14
    assert [s["duration_type"] for s in steps] == ["time"] * 12 + ["open", "time"]
    assert [s["target_type"] for s in steps] == ["power"] * 12 + ["open", "power"]
    assert steps[-2]["wkt_step_name"] == "to exhaustion" and "press lap" in steps[-2]["notes"]
    assert steps[-1]["intensity"] == "cooldown" and steps[-1]["duration_time"] == 300.0
    workout = list(ET.fromstring(protocol_zwo_text(test)).find("workout"))
    assert [s.tag for s in workout] == ["SteadyState"] * 12 + ["FreeRide", "SteadyState"]
    assert workout[-2].get("Duration") == "300"  # RAMP_OPEN_ZWO_S: Zwift wants a length
    assert float(workout[-1].get("Power")) == pytest.approx(80.0 / 242.0, abs=5e-5)
    erg = read_trainer_file(protocol_erg_text(test))
    # 3 min at 100 W, 15 steps of 1 min to 475 W (≤ 2 × 242), 5 min at 80 W: 23 min
    np.testing.assert_allclose(
        erg["rows"][0::2, 1], [100.0, *np.arange(125.0, 476.0, 25.0), 80.0], atol=0.05
    )
    assert erg["rows"][-1, 0] == pytest.approx(23.0, abs=5e-5)
    assert [t[1] for t in erg["texts"][1:-1]] == [
        f"{w:.0f} W: stop when you can no longer hold the target" for w in range(125, 476, 25)
    ]
    mrc = read_trainer_file(protocol_mrc_text(test))
    np.testing.assert_allclose(mrc["rows"][0::2, 1] * 2.42, erg["rows"][0::2, 1], atol=0.0122)
    assert "23.0 min." in mrc["header"]["DESCRIPTION"]


SUBJECT_14 = dict(cp_w=242.0, awc_j=7841.0, recovery_a=0.0772, recovery_b_w=222.5)
"""Table II subject 14 (alpha 0.0441 /s plays no part in a recovery)."""


def test_subject_14_refills_12_kj_in_15_min_at_80_w_against_3_9_kj():
    """Table II subject 14 and the paper's Section IV protocol, by hand:

    P_adj = a·P + b = 0.0772 × 80 + 222.5 = 228.676 W (Eq. 4), so the tank refills at
    CP − P_adj = 242 − 228.676 = 13.324 W (Eq. 3, Eq. 10); 15 min = 900 s refill
    13.324 × 900 = 11 991.6 J, about 12 kJ. The 2 min at CP4 = CP + AWC/240 spend
    D = 7841/240 × 120 = 3920.5 J, about 3.9 kJ (half of AWC, Section IV). The tank is full
    after 3920.5/13.324 = 294.2 s: the test cannot tell the recovery apart.
    """
    refill = interval_refill(
        cp_w=242.0, awc_j=7841.0, recovery_power_w=80.0, recovery_s=900.0,
        recovery_a=0.0772, recovery_b_w=222.5,
    )  # fmt: skip
    assert refill.adjusted_power_w == pytest.approx(228.676, abs=1e-9)
    assert refill.rate_w == pytest.approx(13.324, abs=1e-9)
    assert refill.refill_j == pytest.approx(11991.6, abs=1e-6)
    assert refill.deficit_j == pytest.approx(3920.5, abs=1e-9)
    assert refill.full_after_s == pytest.approx(3920.5 / 13.324, rel=1e-12)
    assert refill.saturated
    test = interval_test(**SUBJECT_14, p_get_w=None, recovery="80w", recovery_min=15)
    (warning,) = test.warnings
    for words in ("P_adj = a*P + b = 228.7 W, 13.3 W below CP", "refills 12.0 kJ",
                  "against the 3.9 kJ spent at CP4, full after 4.9 min",
                  "the test cannot tell the recovery apart"):  # fmt: skip
        assert words in warning
    warning.encode("ascii")  # it travels in an HTTP header
    # in every file: the FIT description whole (within its 254 bytes) and the recovery's note
    messages = decoded(protocol_fit_bytes(test))
    # the warning first: the FIT string's 254 bytes may cut the resistance note after it
    assert messages["workout_mesgs"][0]["wkt_description"].startswith(f"35.0 min. {warning} 3MT")
    assert "refills 12.0 kJ against 3.9 kJ spent" in messages["workout_step_mesgs"][2]["notes"]
    root = ET.fromstring(protocol_zwo_text(test))
    assert warning in root.findtext("description")
    assert "full after 4.9 min" in root.find("workout")[2].find("textevent").get("message")


@pytest.mark.parametrize(
    ("recovery", "minutes", "refill_j", "warned"),
    [
        # 80 W: 13.324 W × 120 s = 1598.9 J, below D − 1 % AWC = 3920.5 − 78.41 = 3842.1 J
        ("80w", 2, 13.324 * 120, False),
        ("80w", 6, 13.324 * 360, True),  # 4796.6 J
        # 0.9·180 = 162 W: P_adj = 12.5064 + 222.5, rate 6.9936 W
        ("0.9get", 6, 6.9936 * 360, False),  # 2517.7 J
        ("0.9get", 15, 6.9936 * 900, True),  # 6294.2 J
        # midway 211 W: P_adj = 16.2892 + 222.5, rate 3.2108 W; 2889.7 J in 15 min
        ("midway", 15, 3.2108 * 900, False),
    ],
)
def test_only_a_recovery_that_fills_the_tank_is_warned(recovery, minutes, refill_j, warned):
    refill = interval_refill(
        cp_w=242.0, awc_j=7841.0, recovery_power_w=recovery_power(recovery),
        recovery_s=60.0 * minutes, recovery_a=0.0772, recovery_b_w=222.5,
    )  # fmt: skip
    assert refill.refill_j == pytest.approx(refill_j, abs=1e-6)
    test = interval_test(**SUBJECT_14, p_get_w=180.0, recovery=recovery, recovery_min=minutes)
    assert bool(test.warnings) is warned and refill.saturated is warned
    assert ("Warning" in test.steps[2].cue) is warned


def recovery_power(recovery):
    return {"80w": 80.0, "0.9get": 162.0, "midway": 211.0}[recovery]


def test_without_a_recovery_model_there_is_no_refill_to_warn_of():
    test = interval_test(cp_w=242.0, awc_j=7841.0, p_get_w=None, recovery_min=15)
    assert test.warnings == () and "Warning" not in test.description("zwo")


def test_an_unknown_format_is_refused_by_name(interval):
    with pytest.raises(InputError, match="no protocol format 'pdf'; the formats are fit, zwo"):
        protocol_file(interval, "pdf")
