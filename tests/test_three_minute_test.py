"""The 3-minute all-out test fit, on tests synthesised from the paper's own model (Eq. 3, Eq. 5)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import curve_fit
from scipy.stats import linregress

from pacinglab.errors import InputError
from pacinglab.physiology.three_minute_test import (
    Effort,
    Fade,
    ThreeMinuteTestFit,
    find_effort,
    first_second_at_max,
    fit_fade,
    fit_three_minute_test,
    fit_warnings,
    linear_start,
    naive_fit,
    no_fade_message,
    three_minute_test_refusals,
)

from support.subjects import TABLE_II
from support.synthetic import (
    ERGOMETER_NOISE_W,
    REALISTIC_NOISE_W,
    TOLERANCE_NOISE_W,
    synthetic_flat_ride,
    synthetic_ramp_test,
    synthetic_step_test,
    synthetic_three_minute_test,
    three_minute_test_analytic,
)

SUBJECTS = sorted(TABLE_II)
SEEDS = (1, 2, 3)


def _fit(subject: int, **options) -> ThreeMinuteTestFit:
    p = TABLE_II[subject]
    options.setdefault("seed", 1)
    return fit_three_minute_test(
        *synthetic_three_minute_test(p["cp_w"], p["awc_j"], p["alpha_per_s"], **options)
    )


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("subject", SUBJECTS)
def test_fit_recovers_table_ii_within_tolerance(subject, seed):
    # A 3 s ramp-up and the noise of an ergometer in ERG mode, 2 W per second, for every subject
    # but Sub 9: the standard errors per watt of noise (tests/support/synthetic.py) then put the
    # tolerances 1.5 W, 2 % and 5 % at 3 or more standard errors (the tightest: Sub 16's AWC,
    # 2 % / (2 × 0.32 %) = 3.1 SE). Sub 9's 1010 J tank is resolved to 2 % only at 0.3 W of
    # noise (2 % / (0.3 × 1.7 %) = 3.9 SE); at more noise one 3MT cannot pin it, whatever the fit.
    p = TABLE_II[subject]
    noise_w = TOLERANCE_NOISE_W if subject == 9 else ERGOMETER_NOISE_W
    fit = _fit(subject, seed=seed, noise_w=noise_w)
    assert fit.cp_w == pytest.approx(p["cp_w"], abs=1.5)
    assert fit.awc_j == pytest.approx(p["awc_j"], rel=0.02)
    assert fit.alpha_per_s == pytest.approx(p["alpha_per_s"], rel=0.05)
    # the effort starts where the generator put it (after 600 s of warm-up) and lasts 180 s;
    # the first second at maximum power is the one after the 3 ramp-up seconds
    assert (fit.effort_start_s, fit.effort_duration_s, fit.alpha_fit_start_s) == (600, 180, 603)


def test_fit_statistics_are_those_of_scipy_curve_fit():
    """From the peak to the end the fit is least squares of P_k = CP + A·exp(−alpha·k):
    scipy's `curve_fit` gives the same parameters and, with s² = SSR/(n − 3), the same
    standard errors of CP and alpha; R² = 1 − SSR/SST and the RMS residual √(SSR/n)."""
    p = TABLE_II[14]
    time_s, power_w = synthetic_three_minute_test(
        p["cp_w"], p["awc_j"], p["alpha_per_s"], seed=1, noise_w=ERGOMETER_NOISE_W
    )
    fit = fit_three_minute_test(time_s, power_w)
    window = (time_s >= fit.alpha_fit_start_s) & (time_s < fit.effort_end_s)
    fade_w = power_w[window]
    k = np.arange(fade_w.size, dtype=float)
    amplitude_w = fade_w[0] - fit.cp_w
    (cp_w, amplitude_w, alpha), covariance = curve_fit(
        lambda k, cp, a, alpha: cp + a * np.exp(-alpha * k),
        k,
        fade_w,
        p0=[fit.cp_w, amplitude_w, fit.alpha_per_s],
    )
    assert (fit.cp_w, fit.alpha_per_s) == pytest.approx((cp_w, alpha), rel=1e-6)
    assert (fit.cp_se_w, fit.alpha_se_per_s) == pytest.approx(
        (math.sqrt(covariance[0, 0]), math.sqrt(covariance[2, 2])), rel=1e-4
    )
    residual_w = cp_w + amplitude_w * np.exp(-alpha * k) - fade_w
    ssr = float(residual_w @ residual_w)
    assert fit.r_squared == pytest.approx(1.0 - ssr / np.sum((fade_w - fade_w.mean()) ** 2))
    assert fit.residual_w == pytest.approx(math.sqrt(ssr / fade_w.size), rel=1e-6)


@pytest.mark.parametrize("subject", SUBJECTS)
def test_noiseless_fit_is_exact(subject):
    # Without noise each second is exactly CP + A·exp(−alpha·k) from the peak on, the model
    # fitted, and the ramp-up spends exactly what the AWC formula adds back: exact to rounding.
    p = TABLE_II[subject]
    fit = _fit(subject, noise_w=0.0)
    assert fit.cp_w == pytest.approx(p["cp_w"], rel=1e-6)
    assert fit.awc_j == pytest.approx(p["awc_j"], rel=1e-6)
    assert fit.alpha_per_s == pytest.approx(p["alpha_per_s"], rel=1e-6)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-9)
    assert fit.residual_w < 1e-6


def test_naive_values_for_sub_16_are_biased_as_the_analysis_predicts():
    # Sub 16 (alpha 0.0248 1/s) all-out from second 0: w_k = AWC·q^k, q = exp(−alpha). The
    # last 30 s average AWC·q^150·(1 − q^30)/30 = 3.9 W above CP, so the paper's CP is that
    # much too high and its AWC = AWC − AWC·q^180 − 180·3.9 W = 8335 J, 9 % too low.
    p = TABLE_II[16]
    predicted = three_minute_test_analytic(p["cp_w"], p["awc_j"], p["alpha_per_s"])
    assert predicted["naive_cp_bias_w"] == pytest.approx(3.87, abs=0.005)
    assert predicted["naive_awc_j"] == pytest.approx(8335, abs=1)
    fit = _fit(16, ramp_s=0)
    # noise of 0.3 W gives the 30-s mean an SE of 0.055 W and the area an SE of ~10 J
    assert fit.cp_naive_w - p["cp_w"] == pytest.approx(predicted["naive_cp_bias_w"], abs=0.2)
    assert fit.awc_naive_j == pytest.approx(predicted["naive_awc_j"], abs=40)
    assert fit.cp_w == pytest.approx(p["cp_w"], abs=1.5)
    assert fit.awc_j == pytest.approx(p["awc_j"], rel=0.02)
    assert fit.alpha_per_s == pytest.approx(p["alpha_per_s"], rel=0.05)


def test_naive_values_match_the_papers_method_when_the_tank_empties():
    # Sub 12 (alpha 0.0458) leaves AWC·q^150 ≈ 6 J at 150 s: the paper's CP is only 0.16 W
    # high (three_minute_test_analytic), and its AWC and alpha are within 1 % and 2 %.
    p = TABLE_II[12]
    predicted = three_minute_test_analytic(p["cp_w"], p["awc_j"], p["alpha_per_s"])
    fit = _fit(12, ramp_s=0, noise_w=0.0)
    assert fit.cp_naive_w == pytest.approx(predicted["naive_cp_w"], abs=1e-9)
    assert fit.awc_naive_j == pytest.approx(predicted["naive_awc_j"], abs=1e-6)
    assert fit.alpha_naive_per_s == pytest.approx(p["alpha_per_s"], rel=0.02)


def test_trimmed_file_gives_the_same_fit_as_the_whole_recording():
    # The same seconds of effort, with or without warm-up and cool-down around them: the effort
    # is found in both, so the fit sees identical samples.
    time_s, power_w = synthetic_three_minute_test(242.0, 7841.0, 0.0441, seed=4)
    whole = fit_three_minute_test(time_s, power_w)
    for before_s, after_s in ((0, 0), (5, 5), (60, 20)):
        piece = power_w[600 - before_s : 780 + after_s]
        trimmed = fit_three_minute_test(np.arange(piece.size, dtype=float), piece)
        assert trimmed.effort_start_s == before_s
        assert trimmed.effort_duration_s == 180
        for name in ("cp_w", "awc_j", "alpha_per_s", "cp_naive_w", "awc_naive_j"):
            assert getattr(trimmed, name) == pytest.approx(getattr(whole, name), rel=1e-12)


def test_standard_errors_are_honest():
    # At 5 W of noise, over 30 seeds per subject, |error| < 2 SE should hold 95 % of the time
    # if the SEs are right; 0.85 allows for the curvature of the fit and the finite sample.
    inside = {"cp": [], "awc": [], "alpha": []}
    for subject in SUBJECTS:
        p = TABLE_II[subject]
        for seed in range(30):
            fit = _fit(subject, seed=1000 * subject + seed, noise_w=REALISTIC_NOISE_W)
            inside["cp"].append(abs(fit.cp_w - p["cp_w"]) < 2 * fit.cp_se_w)
            inside["awc"].append(abs(fit.awc_j - p["awc_j"]) < 2 * fit.awc_se_j)
            inside["alpha"].append(abs(fit.alpha_per_s - p["alpha_per_s"]) < 2 * fit.alpha_se_per_s)
    for name, hits in inside.items():
        assert np.mean(hits) >= 0.85, name


def test_standard_errors_scale_with_noise_as_documented():
    # support/synthetic.py documents, per watt of noise, SEs for Sub 9 of 0.12 W (CP), 18 J (AWC)
    # and 2.2 % (alpha); at 5 W they are five times that, to the precision of the residual.
    fit = _fit(9, seed=7, noise_w=REALISTIC_NOISE_W)
    assert fit.cp_se_w == pytest.approx(5 * 0.12, rel=0.2)
    assert fit.awc_se_j == pytest.approx(5 * 18, rel=0.2)
    assert fit.alpha_se_per_s / 0.0356 == pytest.approx(5 * 0.022, rel=0.2)
    assert fit.residual_w == pytest.approx(REALISTIC_NOISE_W, rel=0.15)


@pytest.mark.parametrize("subject", [6, 9, 11, 12, 14])
def test_clean_test_has_no_warnings(subject):
    # Sub 16 is left out: its slow fade really does leave the tank 4 W above CP at the end.
    assert _fit(subject).warnings == ()


def test_sub_16_warns_that_the_tank_is_not_empty():
    # With the 3 s ramp-up the tank starts emptying ~2 s later than with ramp_s=0 (3.9 W), so
    # the last 30 s sit exp(0.0248·2) higher: 4.1 W, the model's own bias of the paper's CP.
    (warning,) = _fit(16).warnings
    assert warning.startswith("tank not empty at the end")
    assert "biased by 4.1 W" in warning


def test_paced_start_warns_and_still_fits():
    # 20 s at CP + half the available excess before going all-out: the peak comes 23 s after
    # the start. Eq. (3) still holds while pacing, so the fit from the peak is still right.
    fit = _fit(14, paced_start_s=20)
    assert fit.alpha_fit_start_s - fit.effort_start_s == 23
    assert any(w.startswith("paced start: peak power came 23 s") for w in fit.warnings)
    assert fit.cp_w == pytest.approx(242.0, abs=1.5)
    assert fit.awc_j == pytest.approx(7841.0, rel=0.02)


def test_power_rising_at_the_end_warns():
    # +1 W per second over the last 30 s: a fitted rise of 29 W less the fade's last 1.6 W
    # (Sub 14: A·exp(−0.0441·147)·(1 − exp(−0.0441·29))) = 28 W, against a slope SE of
    # 0.3 W/√(Σt²) = 0.006 W/s.
    fit = _fit(14, end_rise_w=30.0)
    assert any(w.startswith("power rising at the end: it climbs 28 W") for w in fit.warnings)


def test_short_effort_warns_and_is_fitted_on_what_there_is():
    # The rider stops after 150 s: w is then AWC·q^147 ≈ 12 J for Sub 14, so the fit still finds
    # CP and AWC; the warning says the test was short.
    fit = _fit(14, effort_s=150)
    assert fit.effort_duration_s == 150
    assert any(
        w.startswith("test shorter than 180 s: the effort ended after 150 s") for w in fit.warnings
    )
    assert fit.cp_w == pytest.approx(242.0, abs=1.5)
    assert fit.awc_j == pytest.approx(7841.0, rel=0.02)


def test_effort_shorter_than_120_s_is_refused():
    with pytest.raises(InputError, match=r"has 100 s of all-out effort; .* at least 120 s"):
        _fit(14, effort_s=100)


def test_ramp_test_is_refused():
    # +1 W per 6 s to 313 W: the hardest 180 s rise by 30 W from its first to its last 30 s
    with pytest.raises(InputError, match=r"power rises through the hardest 180 s .* ramp or step"):
        fit_three_minute_test(*synthetic_ramp_test(seed=1))


@pytest.mark.parametrize("last_step_s", [180, 100])
def test_step_test_is_refused(last_step_s):
    # 3-min steps of 20 W from 130 to 330 W, finishing the last step or giving up after 100 s
    with pytest.raises(InputError, match="ramp or step test"):
        fit_three_minute_test(*synthetic_step_test(seed=1, last_step_s=last_step_s))


def test_flat_ride_is_refused():
    with pytest.raises(InputError, match="no all-out effort found"):
        fit_three_minute_test(*synthetic_flat_ride(seed=1))


def test_all_zero_power_is_refused():
    with pytest.raises(InputError, match="no power above 0 W"):
        fit_three_minute_test(np.arange(600.0), np.zeros(600))


def test_file_shorter_than_120_s_is_refused():
    with pytest.raises(InputError, match=r"3MT file has 95 s of power; .* at least 120 s"):
        fit_three_minute_test(np.arange(95.0), np.full(95, 300.0))


def test_to_dict_holds_the_fit_and_the_warnings():
    fit = _fit(16)
    document = fit.to_dict()
    assert document["cp_w"] == fit.cp_w and document["awc_j"] == fit.awc_j
    assert document["alpha_per_s"] == fit.alpha_per_s
    assert document["warnings"] == list(fit.warnings)
    assert all(math.isfinite(v) for v in document.values() if isinstance(v, float))


# --- refusing what is not a 3MT (thresholds: docs/calibration.md) ---------------------------

ACCEPTANCE_SEEDS = range(10)
ROAD_NOISE_W = 2 * REALISTIC_NOISE_W  # the noisiest road power meter (tests/support/synthetic.py)


@pytest.mark.parametrize("subject", SUBJECTS)
def test_every_generated_table_ii_3mt_is_accepted(subject):
    # Ten seeds at an ergometer's 2 W, a road meter's 5 W and the noisiest 10 W per second. The
    # worst of them: residual 5.2 % of CP (limit 8 %), tank left 1.3 % of AWC (limit 20 %),
    # alpha 0.047 1/s (limit 0.2), the paper's AWC of Sub 9 above 200 J (limit 0).
    p = TABLE_II[subject]
    for noise_w in (ERGOMETER_NOISE_W, REALISTIC_NOISE_W, ROAD_NOISE_W):
        for seed in ACCEPTANCE_SEEDS:
            fit = _fit(subject, seed=seed, noise_w=noise_w)  # raises when refused
            assert fit.residual_w / fit.cp_w < 0.055, (noise_w, seed)
            assert fit.cp_w == pytest.approx(p["cp_w"], abs=5 * fit.cp_se_w), (noise_w, seed)


def test_a_3mt_with_faults_a_coach_can_correct_is_still_fitted():
    # a paced start, a rise at the end and a short test are warned about, not refused
    for options in ({"paced_start_s": 20}, {"end_rise_w": 30.0}, {"effort_s": 150}):
        assert _fit(14, noise_w=REALISTIC_NOISE_W, **options).warnings, options


def test_power_that_does_not_follow_the_fade_is_refused():
    # 40 W of scatter per second around Sub 14's fade: a residual of 42 W, 17 % of CP; the
    # hardest 3 minutes of the real rides in ../shared/data sit at 12-16 %
    with pytest.raises(InputError, match=r"residual is 4\d W RMS, 1\d % of CP .*within 8 %"):
        _fit(14, noise_w=40.0)


def test_an_effort_that_ends_above_its_plateau_is_refused():
    # +200 W over the last 30 s: the paper's CP (last-30-s mean) is 104 W above the fade's, so
    # the area above it, AWC − 180·104 W + the rise's 3.1 kJ, is negative (as for the Edge 810
    # ride, −1567 J)
    with pytest.raises(InputError, match=r"paper's area above CP \(Fig. 2\) is -7\d{3} J"):
        _fit(14, end_rise_w=200.0)


def test_a_sprint_followed_by_steady_riding_is_refused():
    # alpha = 0.3 1/s: the excess falls to 1/e in 3 s (Table II's time constants: 22-40 s)
    with pytest.raises(InputError, match=r"plateau within 3 s of the peak \(alpha 0.30\d 1/s\)"):
        fit_three_minute_test(*synthetic_three_minute_test(242.0, 2000.0, 0.3, seed=1))


def test_a_fade_that_does_not_reach_its_plateau_is_refused():
    # alpha = 0.008 1/s leaves exp(−0.008·177) = 24 % of AWC in the tank after the 180 s
    with pytest.raises(InputError, match=r"leaves 24 % of AWC \(a 3MT leaves under 20 %\)"):
        fit_three_minute_test(*synthetic_three_minute_test(242.0, 7841.0, 0.008, seed=1))


@pytest.mark.parametrize(
    ("cp_w", "awc_j", "alpha_per_s", "message"),
    [
        (40.0, 3000.0, 0.04, r"fitted cp_w = 39.\d W lies outside the athlete range 50–700 W"),
        (300.0, 70000.0, 0.03, r"fitted awc_j = 7\d{4} J lies outside the athlete range"),
    ],
)
def test_a_fit_outside_the_athlete_ranges_is_refused(cp_w, awc_j, alpha_per_s, message):
    with pytest.raises(InputError, match=message):
        fit_three_minute_test(*synthetic_three_minute_test(cp_w, awc_j, alpha_per_s, seed=1))


def test_refusals_of_a_stored_fit_name_every_failed_check():
    # The Ardennes ride's fit before the checks: alpha 0.548 1/s, residual 44.8 W at CP 362.8 W
    ride = replace(_fit(14), cp_w=362.8, awc_j=1700.0, alpha_per_s=0.548, residual_w=44.8)
    refusals = three_minute_test_refusals(ride)
    assert len(refusals) == 3
    assert "12 % of CP" in refusals[0]
    assert "within 2 s of the peak" in refusals[1]
    assert "alpha_per_s = 0.5480 1/s lies outside the athlete range 0.001–0.5 1/s" in refusals[2]
    assert three_minute_test_refusals(_fit(14)) == ()


# --- each warning at its threshold and with its number --------------------------------------


@pytest.mark.parametrize(("paced_start_s", "warned"), [(7, False), (8, True)])
def test_a_peak_more_than_10_s_after_the_start_is_a_paced_start(paced_start_s, warned):
    # The 3 s ramp-up plus the paced seconds put the peak 10 s (not more than PACED_START_S,
    # no warning) or 11 s after the start.
    fit = _fit(14, paced_start_s=paced_start_s)
    assert fit.alpha_fit_start_s - fit.effort_start_s == paced_start_s + 3
    assert any(w.startswith("paced start") for w in fit.warnings) is warned


def test_the_paced_start_warning_gives_the_watts_held_back():
    # Noiseless Sub 14 pacing at CP + half the available excess: each paced second is
    # 0.5·(1 − e^−0.0441)·w = 0.02157·w below the available power, and w falls by that much
    # each second. The ramp-up spends 24.1 + 96.2 J, so the 20 paced seconds start at
    # w = 7720.7 J: mean shortfall = 0.02157 · 7720.7 · (1 − 0.97843^20) / (20 · 0.02157)
    # = 136.3 W.
    fit = _fit(14, paced_start_s=20, noise_w=0.0)
    (warning,) = fit.warnings
    assert warning.startswith(
        "paced start: peak power came 23 s after the start; before it the athlete rode on "
        "average 136 W below what the fitted model says was available."
    )


@pytest.mark.parametrize(("effort_s", "warned"), [(175, False), (174, True)])
def test_an_effort_shorter_than_175_s_is_a_short_test(effort_s, warned):
    fit = _fit(14, effort_s=effort_s)
    assert fit.effort_duration_s == effort_s
    assert any(w.startswith("test shorter than 180 s") for w in fit.warnings) is warned


@pytest.mark.parametrize(
    ("options", "rise_w", "t_ratio"),
    [
        # a clear rise of 3.2 W (t = 18) is under the 5 W that count as rising
        ({"end_rise_w": 4.0}, 3.2, 18.4),
        # 13.2 W over the last 30 s, but within 15 W of noise (t = 1.5, not over 3)
        ({"end_rise_w": 15.0, "noise_w": 15.0, "seed": 3}, 13.2, 1.46),
    ],
)
def test_power_rising_at_the_end_needs_5_w_and_a_slope_over_three_standard_errors(
    options, rise_w, t_ratio
):
    p = TABLE_II[14]
    time_s, power = synthetic_three_minute_test(
        p["cp_w"], p["awc_j"], p["alpha_per_s"], **({"seed": 1} | options)
    )
    tail = linregress(np.arange(30.0), power[750:780])
    assert tail.slope * 29 == pytest.approx(rise_w, abs=0.05)
    assert tail.slope / tail.stderr == pytest.approx(t_ratio, abs=0.05)
    fit = fit_three_minute_test(time_s, power)
    assert not any(w.startswith("power rising") for w in fit.warnings)


def test_the_tank_warning_gives_the_share_of_awc_left():
    # Sub 16's fit leaves 111 J of its 9141 J: 1.2 % (under the 3 % that warn by themselves;
    # the 4.1 W bias of the last 30 s warns)
    fit = _fit(16)
    (warning,) = fit.warnings
    assert "the fitted model leaves 111 J (1.2 % of AWC) and puts the last 30 s 4.1 W" in warning
    assert fit.awc_j == pytest.approx(9141.0, abs=1.0)


# --- the refusals of a fit at their limits and with their numbers ---------------------------


def test_a_fit_exactly_at_every_limit_is_not_refused():
    # residual 20 W = 8 % of CP 250 W, alpha 0.2 1/s, 1600 J left = 20 % of AWC 8000 J: each at
    # its limit, not beyond; the paper's area above CP is positive (0.5 J)
    edge = replace(
        _fit(14),
        cp_w=250.0,
        awc_j=8000.0,
        residual_w=20.0,
        alpha_per_s=0.2,
        tank_left_j=1600.0,
        awc_naive_j=0.5,
    )
    assert three_minute_test_refusals(edge) == ()
    assert three_minute_test_refusals(replace(edge, awc_naive_j=0.0))[0].startswith(
        "the paper's area above CP (Fig. 2) is 0 J, not positive"
    )


@pytest.mark.parametrize(
    "fields",
    [
        {"cp_w": 50.0, "residual_w": 1.0},
        {"cp_w": 700.0},
        {"awc_j": 500.0, "tank_left_j": 0.0},
        {"awc_j": 60000.0},
        {"alpha_per_s": 0.001},
        {"alpha_per_s": 0.2},
    ],
)
def test_a_fit_at_an_end_of_the_athlete_ranges_lies_inside_them(fields):
    assert three_minute_test_refusals(replace(_fit(14), **fields)) == ()


def test_each_refusal_gives_its_numbers():
    clean = _fit(14)
    (residual,) = three_minute_test_refusals(replace(clean, cp_w=250.0, residual_w=225.0))
    assert residual.endswith("the fit's residual is 225 W RMS, 90 % of CP (a 3MT stays within 8 %)")
    (sprint,) = three_minute_test_refusals(replace(clean, alpha_per_s=0.25))
    assert sprint == (
        "the power falls to its plateau within 4 s of the peak (alpha 0.250 1/s): that is a "
        "sprint, not the fade of a 3MT, which takes 5 s or more"
    )
    (plateau,) = three_minute_test_refusals(replace(clean, awc_j=8000.0, tank_left_j=7200.0))
    assert plateau.endswith("the fitted fade leaves 90 % of AWC (a 3MT leaves under 20 %)")
    # an AWC of 0.5 J is positive, so 0.4 J left is 80 % of it
    tiny = three_minute_test_refusals(replace(clean, awc_j=0.5, tank_left_j=0.4))
    assert "the fitted fade leaves 80 % of AWC" in tiny[0]


def test_a_cp_of_zero_or_half_a_watt_is_refused_without_dividing_by_zero():
    # CP 0 W: no residual fraction can be formed, so the residual check refuses; CP 0.5 W with
    # a 0.01 W residual is 2 % of CP, within 8 %. AWC 0 J skips the plateau check.
    zero = three_minute_test_refusals(replace(_fit(14), cp_w=0.0))
    assert "W RMS, inf % of CP" in zero[0]
    half = three_minute_test_refusals(replace(_fit(14), cp_w=0.5, residual_w=0.01))
    assert half == ("the fitted cp_w = 0.5 W lies outside the athlete range 50–700 W",)
    empty = three_minute_test_refusals(replace(_fit(14), awc_j=0.0))
    assert empty == ("the fitted awc_j = 0 J lies outside the athlete range 500–60000 J",)


@pytest.mark.parametrize(
    ("time_s", "power_w", "message"),
    [
        (
            np.arange(900.0),
            np.full(899, 200.0),
            "3MT time and power must be 1-D arrays of one length (got (900,) and (899,)); "
            "resample the file with power_1hz",
        ),
        (
            np.arange(900.0),
            np.where(np.arange(900) == 700, np.nan, 200.0),
            "3MT power has missing or negative samples; resample the file with power_1hz "
            "(it counts missing seconds as 0 W)",
        ),
        (
            np.arange(900.0),
            np.where(np.arange(900) == 700, -5.0, 200.0),
            "3MT power has missing or negative samples; resample the file with power_1hz "
            "(it counts missing seconds as 0 W)",
        ),
        (
            2.0 * np.arange(900.0),
            np.full(900, 200.0),
            "3MT power must be sampled at 1 Hz; resample the file with power_1hz",
        ),
    ],
)
def test_a_3mt_record_with_a_fault_is_refused_with_it(time_s, power_w, message):
    with pytest.raises(InputError) as refused:
        fit_three_minute_test(time_s, power_w)
    assert str(refused.value) == message


@pytest.mark.parametrize(
    ("power_w", "not_this"),
    [
        # 120 s is long enough for the length check (the effort checks refuse it instead)
        (np.full(120, 200.0), "3MT file has 120 s"),
        # half a watt is power above 0 W
        (np.full(900, 0.5), "3MT file has no power above 0 W"),
    ],
)
def test_a_3mt_record_at_the_input_limits_passes_the_input_checks(power_w, not_this):
    with pytest.raises(InputError) as refused:
        fit_three_minute_test(np.arange(power_w.size, dtype=float), power_w)
    assert not str(refused.value).startswith(not_this)


def _geometric_fade(cp_w: float, amplitude_w: float, ratio: float, n: int = 150) -> np.ndarray:
    """P_k = CP + A·ratio^k, k = 0 .. n − 1: Eq. (3) + Eq. (5) at 1 Hz for 0 < ratio < 1,
    exact in the linear form P_k = c0 + c1·k + c2·E_k with c2 = ratio − 1 for any ratio."""
    return cp_w + amplitude_w * ratio ** np.arange(n, dtype=float)


@pytest.mark.parametrize(
    "fade_w",
    [
        # a rising power: ratio 1.01, decay 1 − ratio = −0.01 below 0; the first second is
        # below the plateau the last 30 s give, so the amplitude's floor of 1 W holds
        _geometric_fade(250.0, 10.0, 1.01),
        # an oscillating one: ratio −0.5, decay 1.5 above 1; P_0 − CP = 40 W
        _geometric_fade(250.0, 40.0, -0.5),
    ],
)
def test_the_fade_fit_starts_from_the_last_30_s_when_the_linear_form_gives_no_decay(fade_w):
    """Where the linear form's decay 1 − exp(−alpha) lies outside 0 to 1, the start is CP =
    the last-30-s mean, A = P_0 − CP (at least 1 W), alpha = 0.035 1/s (the middle of Table
    II's 0.025-0.046)."""
    start = linear_start(fade_w)
    cp_w = float(np.mean(fade_w[-30:]))
    assert start.tolist() == [cp_w, max(fade_w[0] - cp_w, 1.0), 0.035]
    assert start[1] == (1.0 if fade_w[0] < cp_w else pytest.approx(40.0, abs=1e-6))


def test_the_linear_form_starts_the_fade_fit_at_the_answer_for_a_noiseless_fade():
    """For a noiseless fade the linear form is exact: CP, A and alpha = −ln(ratio)."""
    start = linear_start(_geometric_fade(242.0, 300.0, math.exp(-0.0441)))
    assert start == pytest.approx([242.0, 300.0, 0.0441], rel=1e-9)


def test_a_fade_fit_that_rises_to_its_plateau_is_refused():
    """P_k = 300 − 50·exp(−0.03·k): the fit is exact, with alpha = 0.03 1/s > 0 but an
    amplitude of −50 W: power rises to its plateau, which no all-out effort does."""
    with pytest.raises(InputError) as refused:
        fit_fade(_geometric_fade(300.0, -50.0, math.exp(-0.03)))
    assert str(refused.value) == (
        "power does not fade from the peak the way an all-out effort does (the fitted decay "
        "rate is 0.0300 1/s); check that the file holds a 3-minute all-out test"
    )


@pytest.mark.parametrize("amplitude_w", [300.0, 0.5])
def test_the_fade_fit_of_a_noiseless_fade_is_exact(amplitude_w):
    """Any positive amplitude fades, half a watt too; the fit is exact (no residual, R² 1)."""
    fade = fit_fade(_geometric_fade(242.0, amplitude_w, math.exp(-0.0441)))
    assert (fade.cp_w, fade.amplitude_w, fade.alpha_per_s) == pytest.approx(
        (242.0, amplitude_w, 0.0441), rel=1e-8
    )
    assert fade.residual_w == pytest.approx(0.0, abs=1e-8)
    assert fade.r_squared == pytest.approx(1.0, abs=1e-12)


FADE_AT_MAX = Fade(
    cp_w=250.0,
    amplitude_w=200.0,
    alpha_per_s=0.05,
    covariance=np.eye(3),
    var_w2=1.0,
    r_squared=1.0,
    residual_w=1.0,
    residuals_w=np.zeros(3),
)


def _model_w(k: int) -> float:
    """FADE_AT_MAX at k seconds after the peak (k < 0 before it)."""
    return FADE_AT_MAX.cp_w + FADE_AT_MAX.amplitude_w * math.exp(-FADE_AT_MAX.alpha_per_s * k)


@pytest.mark.parametrize(
    ("below_w", "first"),
    [
        ({}, 2),  # every second back to the onset is at the model's power: all at maximum
        ({7: 3.1}, 8),  # second 7 is more than 3 residuals (3 W) below the model: it is not
        ({7: 2.9, 5: 3.5}, 6),  # within 3 W at 7 s, not at 5 s
    ],
)
def test_the_first_second_at_maximum_power_steps_back_along_the_fitted_fade(below_w, first):
    """Peak at second 12, onset at 2: the seconds before the peak that lie within 3 RMS
    residuals of the fade extrapolated back, CP + A·exp(−alpha·k) with k = −1, −2, ..., are at
    maximum power too (the model rises 10 W a second there, so k off by one leaves it)."""
    p = np.zeros(100)
    p[1:12] = [_model_w(second - 12) for second in range(1, 12)]
    for second, off_w in below_w.items():
        p[second] -= off_w
    effort = Effort(hardest=2, onset=2, peak=12, end=100)
    assert first_second_at_max(p, effort, FADE_AT_MAX) == first


@pytest.mark.parametrize("peak", [0, 2])
def test_the_papers_reading_of_an_effort_against_a_slow_reference(peak):
    """naive_fit, against the paper's method written out second by second: CP the mean of the
    last 30 s, AWC the area above it, w from AWC down (Eq. 3) taken mid-second, and alpha the
    least-squares slope through the origin of P − CP against w from the peak on (Eq. 5)."""
    rng = np.random.default_rng(5)
    effort_w = np.concatenate(([400.0, 600.0], _geometric_fade(250.0, 450.0, 0.96, 178)))
    effort_w = effort_w + rng.normal(0.0, 3.0, effort_w.size)
    cp_w = sum(effort_w[-30:]) / 30
    awc_j = sum(p - cp_w for p in effort_w)
    w_j, w_mid_j = awc_j, []
    for p in effort_w:
        w_mid_j.append(w_j - (p - cp_w) / 2)
        w_j -= p - cp_w
    xy = sum(w * (p - cp_w) for w, p in zip(w_mid_j[peak:], effort_w[peak:], strict=True))
    xx = sum(w * w for w in w_mid_j[peak:])
    assert naive_fit(effort_w, peak) == pytest.approx((cp_w, awc_j, xy / xx), rel=1e-12)


CLIMBS = "power climbs to the hardest 3 minutes"
NO_FADE = "no all-out effort found: the hardest 3 minutes do not fade"


@pytest.mark.parametrize(
    ("before_s", "before_w", "message"),
    [
        (90, 240.0, CLIMBS),  # 90 s before, at 80 % of the 300 W effort: a step up
        (89, 240.0, NO_FADE),  # under 90 s of riding before: too little to call a climb
        (60, 240.0, NO_FADE),
        (90, 291.0, CLIMBS),  # 97 %, the upper end
        (90, 291.5, NO_FADE),
        (90, 239.5, NO_FADE),
        (90, 150.0, NO_FADE),  # 50 %: not a step, a flat ride after an easy start
    ],
)
def test_a_flat_hardest_3_minutes_after_80_to_97_percent_of_them_is_a_climb(
    before_s, before_w, message
):
    """The file starts with `before_s` at `before_w`, then 180 s at 300 W: the 3 min before
    the hardest (as much as there is, 90 s or more) averaging 80-97 % of them is a step test."""
    p = np.concatenate((np.full(before_s, before_w), np.full(180, 300.0), np.full(60, 100.0)))
    effort = Effort(hardest=before_s, onset=before_s, peak=before_s, end=before_s + 180)
    assert no_fade_message(p, effort, 300.0, 300.0).startswith(message)


def _sprint(before_w: list[float], fade_s: int = 180) -> np.ndarray:
    """A file of `before_w`, then a 700 W peak fading to 250 W (alpha 0.04 1/s) for `fade_s`,
    then 60 s at 100 W."""
    fade_w = _geometric_fade(250.0, 450.0, math.exp(-0.04), fade_s)
    return np.concatenate((before_w, fade_w, np.full(60, 100.0)))


@pytest.mark.parametrize(
    ("p", "onset", "peak"),
    [
        # the file starts at its peak: the effort and its fit start at second 0
        (_sprint([]), 0, 0),
        # 3 s at 100 W, 600 W, then the peak: the floor is 100 W, half way to the peak 400 W
        # is first reached at second 3, and 15 % of the rise (190 W) not before it: onset 3
        (_sprint([100.0, 100.0, 100.0, 600.0]), 3, 4),
        # 30 s at 200 W, 30 s at 0 W, 88 s at 200 W, 260 W and 450 W, the peak at 150 s: the
        # 120 s before the peak hold 30 s at 0 W, so their 25th percentile, the floor, is
        # 0 + 0.75·200 = 150 W; 15 % of the rise above it is 232.5 W, which 260 W passes:
        # onset 148 (with a floor of 200 W, from 150 s or the 26th percentile, it is 149)
        (_sprint([200.0] * 30 + [0.0] * 30 + [200.0] * 88 + [260.0, 450.0]), 148, 150),
    ],
)
def test_the_sprint_starts_where_power_first_rises_15_percent_above_its_floor(p, onset, peak):
    effort = find_effort(p)
    assert (effort.onset, effort.peak) == (onset, peak)


def test_the_ramp_check_looks_for_the_hardest_10_s_in_the_second_half():
    """180 s at 100 W, rising to 120 W over the last 30 s, with 10 s at 500 W from 40 s and 11 s
    at 475 W from 100 s: the hardest 10 s (5000 J against 4750 J) lie in the first half, so
    this is no ramp test (the hardest 11 s, 5225 J against 5100 J, would be in the second)."""
    p = np.full(180, 100.0)
    p[40:50] = 500.0
    p[100:111] = 475.0
    p[150:] = 120.0
    effort = find_effort(p)
    assert (effort.hardest, effort.onset, effort.peak) == (0, 40, 40)


def _tail_rising(rise_w: float, t_ratio: float | None) -> np.ndarray:
    """30 s from 300 W rising by `rise_w`, with noise orthogonal to the line scaled so that the
    slope is `t_ratio` standard errors (no noise for None)."""
    t = np.arange(30.0) - 14.5
    line_w = 300.0 + rise_w / 29.0 * (t + 14.5)
    if t_ratio is None:
        return line_w
    pattern = (-1.0) ** np.arange(30) * (1.0 + 0.1 * np.arange(30))
    pattern -= pattern.mean()
    pattern -= (pattern @ t) / (t @ t) * t
    # SE of the slope = sqrt(c²·|pattern|² / 28 / Σt²): c for the given slope / SE
    c = rise_w / 29.0 * math.sqrt(28.0 * (t @ t)) / t_ratio / math.sqrt(pattern @ pattern)
    return line_w + c * pattern


@pytest.mark.parametrize(
    ("rise_w", "t_ratio", "warned"),
    [
        (5.01, None, True),  # a straight rise of 5.01 W (its SE 0): at least 5 W
        (4.99, None, False),
        (10.0, 3.02, True),  # t just over 3
        (10.0, 2.95, False),  # t just under 3
    ],
)
def test_power_rising_at_the_end_is_5_w_over_the_last_30_s_at_t_over_3(rise_w, t_ratio, warned):
    """Sub 14's clean fit with the last 30 s of its effort replaced: the rise is the least-
    squares slope times 29 s and t its ratio to its standard error, as linregress computes
    them."""
    time_s, power = synthetic_three_minute_test(242.0, 7841.0, 0.0441, seed=1, noise_w=0.0)
    fit = fit_three_minute_test(time_s, power)
    end = round(fit.effort_end_s)
    power = power.copy()
    power[end - 30 : end] = _tail_rising(rise_w, t_ratio)
    tail = linregress(np.arange(30.0), power[end - 30 : end])
    assert tail.slope * 29 == pytest.approx(rise_w, rel=1e-9)
    if t_ratio is not None:
        assert tail.slope / tail.stderr == pytest.approx(t_ratio, rel=1e-9)
    effort = Effort(
        hardest=round(fit.effort_start_s),
        onset=round(fit.effort_start_s),
        peak=round(fit.alpha_fit_start_s),
        end=end,
    )
    fade = fit_fade(power[effort.peak : end])
    warnings = fit_warnings(power, effort, fit, fade)
    assert any(w.startswith("power rising at the end") for w in warnings) is warned


def test_the_papers_reading_is_taken_over_the_effort_from_its_peak():
    """The naive values of a fit are the paper's reading (`naive_fit`, checked against a slow
    reference above) of the seconds from the onset to the end, with Eq. (5)'s slope fitted from
    the peak, 3 s after the onset here."""
    time_s, power = synthetic_three_minute_test(242.0, 7841.0, 0.0441, seed=1)
    fit = fit_three_minute_test(time_s, power)
    onset, peak, end = int(fit.effort_start_s), int(fit.alpha_fit_start_s), int(fit.effort_end_s)
    assert peak - onset == 3
    expected = naive_fit(power[onset:end], peak - onset)
    assert (fit.cp_naive_w, fit.awc_naive_j, fit.alpha_naive_per_s) == pytest.approx(
        expected, rel=1e-12
    )
    from_onset = naive_fit(power[onset:end], 0)
    assert abs(from_onset[2] - expected[2]) > 1e-6 * expected[2]


def test_the_awc_standard_error_is_the_delta_method_on_curve_fit_s_covariance():
    """AWC = Σ (P − CP) over the ramp's seconds above CP + A/(1 − exp(−alpha)): its variance is
    ∇AWC·C·∇AWC with C from scipy's `curve_fit` and the gradient by central differences (the
    ramp's seconds held), plus s² = SSR/(n − 3) for each ramp second's own noise."""
    time_s, power_w = synthetic_three_minute_test(
        242.0, 7841.0, 0.0441, seed=1, noise_w=ERGOMETER_NOISE_W
    )
    fit = fit_three_minute_test(time_s, power_w)
    onset, peak, end = int(fit.effort_start_s), int(fit.alpha_fit_start_s), int(fit.effort_end_s)
    fade_w = power_w[peak:end]
    k = np.arange(fade_w.size, dtype=float)
    x, covariance = curve_fit(
        lambda k, cp, a, alpha: cp + a * np.exp(-alpha * k),
        k,
        fade_w,
        p0=[fit.cp_w, fade_w[0] - fit.cp_w, fit.alpha_per_s],
    )
    ramp_w = power_w[onset:peak]
    above = ramp_w > x[0]
    assert 1 <= above.sum() <= 3  # the 3 s ramp: its seconds above CP

    def awc_j(cp_w, amplitude_w, alpha):
        return float(np.sum(ramp_w[above] - cp_w)) + amplitude_w / -math.expm1(-alpha)

    steps = (1e-4, 1e-3, 1e-7)
    gradient = np.array(
        [
            (awc_j(*(x + h * np.eye(3)[i])) - awc_j(*(x - h * np.eye(3)[i]))) / (2 * h)
            for i, h in enumerate(steps)
        ]
    )
    residual_w = x[0] + x[1] * np.exp(-x[2] * k) - fade_w
    s2 = float(residual_w @ residual_w) / (fade_w.size - 3)
    expected_j = math.sqrt(gradient @ covariance @ gradient + above.sum() * s2)
    assert fit.awc_j == pytest.approx(awc_j(*x), rel=1e-6)
    assert fit.awc_se_j == pytest.approx(expected_j, rel=1e-4)


def test_a_hardest_3_minutes_fading_by_less_than_2_percent_is_no_all_out_effort():
    """10 min at 100 W, then 30 s at 305.5 W and 150 s at 300 W: the first 30 s lie 5.5 W above
    the last 30 s, over the 5 W floor but under 2 % of 300 W = 6 W: it does not fade."""
    power = np.concatenate(
        (np.full(600, 100.0), np.full(30, 305.5), np.full(150, 300.0), np.full(120, 100.0))
    )
    with pytest.raises(InputError) as refused:
        fit_three_minute_test(np.arange(power.size, dtype=float), power)
    assert str(refused.value).startswith(
        "no all-out effort found: the hardest 3 minutes do not fade (first 30 s 306 W, last "
        "30 s 300 W)"
    )


def test_the_fade_is_fitted_from_the_first_second_at_maximum_not_the_highest():
    """Sub 9 fades 1.3 W/s, under the 2 W noise of an ergometer: in this seed the highest second
    comes 2 s after the ramp-up (605 s), but 603 and 604 s lie within 3 RMS residuals of the
    fade extrapolated back, so the fit starts at 603 s, the first second at maximum."""
    p = TABLE_II[9]
    time_s, power_w = synthetic_three_minute_test(
        p["cp_w"], p["awc_j"], p["alpha_per_s"], seed=1, noise_w=2.0
    )
    fit = fit_three_minute_test(time_s, power_w)
    assert 600 + int(np.argmax(power_w[600:780])) == 605
    assert fit.alpha_fit_start_s == 603.0
