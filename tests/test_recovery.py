"""Recovery-model fit (the paper's Section IV, Eq. (2) and (4)) against interval tests simulated
by the model itself, where the true a and b are known (Table II)."""

import dataclasses
import json
import math
import re

import numpy as np
import pytest
from scipy.stats import linregress

from pacinglab.errors import InputError
from pacinglab.physiology.recovery import (
    IntervalTestAnalysis,
    analyse_interval_test,
    fit_recovery_model,
    implausible_line,
)

from support.subjects import TABLE_II
from support.synthetic_intervals import (
    FIG4_NOISE_W,
    FIG4_P_GET_W,
    NOISE_W,
    PROTOCOLS,
    RAMP_UP_FRACTIONS,
    fig4_interval_tests,
    synthetic_interval_test,
    true_recovered_j,
)

# Required accuracy of the fit: a within 0.01 and b within 3 W (1-1.5 % of b in Table II).
A_TOLERANCE = 0.01
B_TOLERANCE_W = 3.0


def _interval_test(subject: int, power_w: float, recovery_s: int, **options):
    p = TABLE_II[subject]
    return synthetic_interval_test(
        p["cp_w"],
        p["awc_j"],
        p["alpha_per_s"],
        p["recovery_a"],
        p["recovery_b_w"],
        recovery_power_w=power_w,
        recovery_s=recovery_s,
        **options,
    )


def _analyse(subject: int, time_s, power_w, *, with_alpha: bool = True, label: str = ""):
    p = TABLE_II[subject]
    return analyse_interval_test(
        time_s,
        power_w,
        cp_w=p["cp_w"],
        awc_j=p["awc_j"],
        alpha_per_s=p["alpha_per_s"] if with_alpha else None,
        label=label,
    )


def _truly_saturated(subject: int, power_w: float, recovery_s: float) -> bool:
    p = TABLE_II[subject]
    rate_w = p["cp_w"] - p["recovery_a"] * power_w - p["recovery_b_w"]
    return recovery_s * rate_w >= p["awc_j"] / 2


def _noisy_protocol(subject: int) -> list[IntervalTestAnalysis]:
    analyses = []
    for i, (power_w, recovery_s) in enumerate(PROTOCOLS[subject]):
        time_s, power = _interval_test(
            subject, power_w, recovery_s, seed=100 * subject + i, noise_w=NOISE_W.get(subject, 2.0)
        )
        analyses.append(_analyse(subject, time_s, power, label=f"{power_w} W {recovery_s} s #{i}"))
    return analyses


def _noiseless(subject: int, power_w: float, recovery_s: int, **kw):
    return _interval_test(
        subject,
        power_w,
        recovery_s,
        seed=0,
        noise_w=0.0,
        all_out_shortfall=0.0,
        meter_resolution_w=0.0,
        **kw,
    )


def _sub14_with(recovery_s: int, stretch: slice, power_w):
    """Sub 14's noiseless test recovering at 160 W for `recovery_s`, `stretch` ridden at
    `power_w` instead."""
    time_s, power = _noiseless(14, 160, recovery_s)
    power = power.copy()
    power[stretch] = power_w
    return time_s, power


@pytest.mark.parametrize("subject", sorted(TABLE_II))
def test_fit_recovers_table_ii_from_noisy_tests(subject):
    """The fit returns Table II's a and b; saturated tests are found and kept out of it."""
    p = TABLE_II[subject]
    analyses = _noisy_protocol(subject)

    # Each test is flagged exactly when the model refilled the tank (T·rate ≥ AWC/2). The
    # protocols keep every unsaturated test well below AWC/2 (99 J for subject 9, whose margin
    # is 3·1 W·√300 ≈ 52 J; 244 J or more for the others, whose margins are 90-150 J).
    flagged = [t.saturated for t in analyses]
    expected = [_truly_saturated(subject, pw, ts) for pw, ts in PROTOCOLS[subject]]
    assert flagged == expected
    assert any(expected), "each protocol includes saturated tests that must be excluded"

    fit = fit_recovery_model(analyses)
    assert len(fit.points) >= 2
    assert fit.recovery_a == pytest.approx(p["recovery_a"], abs=A_TOLERANCE)
    assert fit.recovery_b_w == pytest.approx(p["recovery_b_w"], abs=B_TOLERANCE_W)
    # Only the unsaturated tests went into the points.
    assert sum(pt.n_tests for pt in fit.points) == flagged.count(False)

    # Fitting the saturated tests as if they were not saturated biases the line: their w_rec is
    # only the deficit, so their P_adj sits above a·P + b, most at 80 W after 6 or 15 min.
    # For subject 9 the bias even tips a below 0, which the fit refuses as no recovery model.
    naive = fit_recovery_model([dataclasses.replace(t, saturated=False) for t in analyses])
    if naive.recovery_a is None:
        assert subject == 9 and "fitted a = -" in naive.reason
    else:
        a_off = abs(naive.recovery_a - p["recovery_a"])
        b_off = abs(naive.recovery_b_w - p["recovery_b_w"])
        assert a_off > A_TOLERANCE or b_off > B_TOLERANCE_W


@pytest.mark.parametrize("subject", [9, 14])
def test_r_squared_and_rms_residual_are_those_of_the_least_squares_line(subject):
    """With three or more points the fit reports the line's R² = r² (Pearson's r, scipy's
    linregress computes it independently) and the root-mean-square distance of the points
    from it; the line is the least-squares one through the noisy tests' points."""
    fit = fit_recovery_model(_noisy_protocol(subject))
    p_w = np.array([point.recovery_power_w for point in fit.points])
    p_adj_w = np.array([point.adjusted_power_w for point in fit.points])
    assert p_w.size >= 3
    line = linregress(p_w, p_adj_w)
    assert (fit.recovery_a, fit.recovery_b_w) == pytest.approx((line.slope, line.intercept))
    assert fit.r_squared == pytest.approx(line.rvalue**2, rel=1e-9)
    assert 0.0 < fit.r_squared < 1.0
    residual_w = p_adj_w - (line.slope * p_w + line.intercept)
    assert fit.rms_residual_w == pytest.approx(math.sqrt(np.mean(residual_w**2)), rel=1e-9)


@pytest.mark.parametrize(
    ("subject", "power_w", "recovery_s"),
    [(14, 80, 120), (14, 200, 900), (14, 80, 900), (9, 225, 45), (9, 80, 120), (16, 160, 360)],
)
def test_noiseless_recovered_energy_is_exact(subject, power_w, recovery_s):
    """Without noise w_rec = min(AWC/2, T·(CP − a·P − b)) (Eq. (10) with the cap at AWC).

    The phase sums are exact and the residual formula S_N/(e^(alpha·N) − 1) is exact for 1 s
    means of the exponential decay, so only float rounding remains (relative 1e-6).
    """
    p = TABLE_II[subject]
    time_s, power = _noiseless(subject, power_w, recovery_s)
    analysis = _analyse(subject, time_s, power)
    expected_j = true_recovered_j(
        p["cp_w"],
        p["awc_j"],
        p["recovery_a"],
        p["recovery_b_w"],
        recovery_power_w=power_w,
        recovery_s=recovery_s,
    )
    assert analysis.recovered_j == pytest.approx(expected_j, rel=1e-6)
    # Phases as simulated: 600 s warm-up, 120 s CP4, the recovery, a 180 s all-out.
    assert (analysis.cp4_start_s, analysis.cp4_end_s) == (600.0, 720.0)
    assert analysis.recovery_s == recovery_s
    assert analysis.recovery_power_w == pytest.approx(power_w, rel=1e-12)
    assert (analysis.all_out_start_s, analysis.all_out_end_s) == (
        720.0 + recovery_s,
        900.0 + recovery_s,
    )
    # CP4 = CP + AWC/240 for 120 s spends exactly AWC/2.
    assert analysis.deficit_j == pytest.approx(p["awc_j"] / 2, rel=1e-12)
    assert analysis.saturated == (expected_j == p["awc_j"] / 2)
    # Eq. (2).
    assert analysis.adjusted_power_w == pytest.approx(p["cp_w"] - expected_j / recovery_s)


def test_noiseless_fit_is_exact_and_groups_close_powers():
    """Unsaturated noiseless tests lie on P_adj = a·P + b, so least squares returns a and b.

    160 W and 163 W are within 5 W and are averaged as one recovery power (Fig. 6), giving
    two points; the tests at 80 W for 6 and 15 min refill the tank and are dropped.
    """
    p = TABLE_II[14]
    protocol = [(160, 120), (163, 360), (200, 120), (200, 900), (80, 360), (80, 900)]
    analyses = [_analyse(14, *_noiseless(14, pw, ts), label=f"{pw} W") for pw, ts in protocol]
    fit = fit_recovery_model(analyses)
    assert [t.saturated for t in analyses] == [False, False, False, False, True, True]
    assert [pt.n_tests for pt in fit.points] == [2, 2]
    assert fit.points[0].recovery_power_w == pytest.approx(161.5)
    assert fit.recovery_a == pytest.approx(p["recovery_a"], abs=1e-7)
    assert fit.recovery_b_w == pytest.approx(p["recovery_b_w"], abs=1e-5)
    assert fit.rms_residual_w == pytest.approx(0.0, abs=1e-6)
    assert fit.r_squared is None  # two points always lie on a line
    assert fit.reason is None

    document = json.loads(json.dumps(fit.to_dict()))
    assert document["recovery_a"] == fit.recovery_a
    assert document["recovery_b_w"] == fit.recovery_b_w
    assert len(document["tests"]) == len(protocol)
    assert document["tests"][4]["saturated"] is True
    assert any("refilled the tank" in w for w in document["warnings"])


def test_without_alpha_the_residual_is_zero_and_w_rec_a_lower_bound():
    """Without alpha the tank is taken as empty at the end: w_rec falls short by exactly the
    energy left, w_start·e^(−alpha·(0.35 + 0.75 + 178)) for the simulated ramp and effort."""
    subject, power_w, recovery_s = 16, 160, 360
    p = TABLE_II[subject]
    time_s, power = _noiseless(subject, power_w, recovery_s)
    with_alpha = _analyse(subject, time_s, power)
    without = _analyse(subject, time_s, power, with_alpha=False)

    start_j = p["awc_j"] / 2 + with_alpha.recovered_j
    effort_s = sum(RAMP_UP_FRACTIONS) + 180 - len(RAMP_UP_FRACTIONS)
    left_j = start_j * math.exp(-p["alpha_per_s"] * effort_s)
    assert with_alpha.residual_j == pytest.approx(left_j, rel=1e-9)
    assert without.residual_j == 0.0
    assert with_alpha.recovered_j - without.recovered_j == pytest.approx(left_j, rel=1e-9)
    assert any("lower bound" in w for w in without.warnings)


def test_one_recovery_power_left_gives_no_parameters_and_says_why():
    """Two 80 W tests refill subject 9's 505 J in 23 s; only 200 W is left, and a line needs two."""
    protocol = [(80, 120), (80, 360), (200, 30), (202, 30)]
    analyses = [_analyse(9, *_noiseless(9, pw, ts)) for pw, ts in protocol]
    fit = fit_recovery_model(analyses)
    assert fit.recovery_a is None and fit.recovery_b_w is None
    assert fit.reason == (
        "only one recovery power (201 W) left after dropping 2 saturated tests; a and b need "
        "tests at two or more recovery powers: add a shorter or harder recovery"
    )
    assert fit.to_dict()["reason"] == fit.reason

    all_saturated = fit_recovery_model(analyses[:2])
    assert all_saturated.recovery_a is None
    assert all_saturated.reason.startswith("no unsaturated test left after dropping 2 saturated")


def test_tests_with_different_cp_are_refused():
    """One rider, one CP: mixing analyses done with different CP values is a mistake."""
    time_s, power = _noiseless(14, 160, 120)
    first = _analyse(14, time_s, power)
    second = dataclasses.replace(first, cp_w=first.cp_w + 10)
    with pytest.raises(InputError, match="different CP"):
        fit_recovery_model([first, second])
    with pytest.raises(InputError, match="no interval tests"):
        fit_recovery_model([])


def test_no_cp4_interval_is_refused():
    """A ride entirely below CP has no CP4 interval to start from."""
    cp_w = TABLE_II[14]["cp_w"]
    power = np.full(1800, 0.7 * cp_w)
    with pytest.raises(InputError, match="no effort above CP"):
        _analyse(14, np.arange(power.size, dtype=float), power)


def test_missing_all_out_is_refused():
    """A record cut off during the recovery has the CP4 interval but no all-out."""
    time_s, power = _noiseless(14, 160, 300)
    cut = 600 + 120 + 200
    with pytest.raises(InputError, match="no all-out"):
        _analyse(14, time_s[:cut], power[:cut])


def test_short_recovery_is_refused():
    """A 20 s recovery is shorter than the 30 s the analysis needs."""
    time_s, power = _noiseless(14, 160, 20)
    with pytest.raises(InputError, match="lasts 20 s"):
        _analyse(14, time_s, power)


def test_recovery_above_cp_is_refused():
    """A 'recovery' 10 W above CP merges the CP4 interval and the all-out into one effort."""
    time_s, power = _noiseless(14, TABLE_II[14]["cp_w"] + 10, 300)
    with pytest.raises(InputError, match="without a break, where the protocol"):
        _analyse(14, time_s, power)


def test_recovery_averaging_above_cp_is_refused():
    """Surges of 20 s (too short for a hard phase) every 31 s average above CP: no recovery."""
    recovery = slice(720 + 15, 720 + 300 - 15)
    surges_w = np.where(np.arange(270) % 31 < 20, 3.0 * TABLE_II[14]["cp_w"], 200.0)
    time_s, power = _sub14_with(300, recovery, surges_w)
    with pytest.raises(InputError, match=r"averages .* not below CP"):
        _analyse(14, time_s, power)


def test_record_not_at_1_hz_is_refused():
    """Phase sums assume 1 s per sample."""
    time_s, power = _noiseless(14, 160, 120)
    with pytest.raises(InputError, match="1 Hz"):
        _analyse(14, time_s * 2, power)


# --- recognising the Fig. 4 protocol ------------------------------------------------------


@pytest.mark.parametrize("subject", sorted(TABLE_II))
def test_every_generated_interval_test_is_recognised(subject):
    """Five seeds of every protocol test pass the protocol checks (docs/calibration.md); the
    shortest all-out above CP among them is Sub 9's, about 115 s (limit 60 s)."""
    for seed in range(5):
        for i, (power_w, recovery_s) in enumerate(PROTOCOLS[subject]):
            time_s, power = _interval_test(
                subject,
                power_w,
                recovery_s,
                seed=1000 * seed + i,
                noise_w=NOISE_W.get(subject, 2.0),
            )
            test = _analyse(subject, time_s, power)  # raises when refused
            assert test.cp4_end_s - test.cp4_start_s == 120, (seed, power_w, recovery_s)
            assert test.all_out_end_s - test.all_out_start_s >= 110, (seed, power_w, recovery_s)


def test_an_effort_before_the_cp4_interval_is_not_the_protocol():
    """A 60 s surge at 400 W in the warm-up makes three efforts above CP where Fig. 4 has two."""
    time_s, power = _sub14_with(120, slice(200, 260), 400.0)
    with pytest.raises(
        InputError, match=r"holds 3 efforts above CP \(242 W\) .* minutes 3, 10, 14"
    ):
        _analyse(14, time_s, power)


def test_a_long_first_effort_is_not_a_cp4_interval():
    """A step test's 3-min steps above CP: its first hard phase lasts far longer than 2 min."""
    # 7 min at 260 W instead of 2 min at CP4 = 274.7 W, then 3 min rest
    time_s, power = _sub14_with(600, slice(600, 1020), 260.0)
    with pytest.raises(InputError, match=r"first effort above CP \(242 W\) lasts 420 s"):
        _analyse(14, time_s, power)


def test_a_last_effort_that_does_not_fade_is_not_an_all_out():
    """3 min at a steady 300 W after the recovery: no sprint, no fade towards CP."""
    time_s, power = _sub14_with(120, slice(840, 1020), 300.0)
    with pytest.raises(
        InputError, match=r"does not fade as an all-out does \(first 30 s 300 W, last 30 s 300 W\)"
    ):
        _analyse(14, time_s, power)


def test_recovering_more_than_was_spent_is_refused():
    """Sub 14's test read with AWC 4000 J (true 7841 J): the all-out spends the true tank, so
    w_rec = 7841 − 4000 + 858 J (2 min at 160 W recover CP − (a·P + b) = 7.15 J each second)
    = 4699 J, 779 J more than the 120 s · AWC/240 = 3920 J the CP4 interval spent."""
    p = TABLE_II[14]
    time_s, power = _noiseless(14, 160, 120)
    with pytest.raises(InputError, match=r"w_rec = 469\d J, 7\d\d J more than the 392\d J"):
        analyse_interval_test(time_s, power, cp_w=p["cp_w"], awc_j=4000.0, alpha_per_s=0.0441)


def test_a_tank_that_loses_energy_below_cp_is_refused():
    """Read with AWC 12000 J, the same test 'loses' 12000 − 7841 − 858 = 3301 J while riding
    160 W, below CP: the paper's protocol assumes recovery there (Section IV)."""
    p = TABLE_II[14]
    time_s, power = _noiseless(14, 160, 120)
    with pytest.raises(
        InputError, match=r"the tank lost 330\d J during a recovery ridden below CP"
    ):
        analyse_interval_test(time_s, power, cp_w=p["cp_w"], awc_j=12000.0, alpha_per_s=0.0441)


def test_the_saturation_warning_states_the_comparison_it_makes():
    """15 min at 80 W refill Sub 14's tank: w_rec equals the deficit up to the noise margin."""
    time_s, power = _interval_test(14, 80, 900, seed=3)
    test = _analyse(14, time_s, power, label="t.csv")
    assert test.saturated
    assert abs(test.recovered_j - test.deficit_j) <= test.saturation_margin_j
    (warning,) = test.warnings
    assert warning.startswith("t.csv: the recovery (900 s at 80 W) refilled the tank: ")
    assert (
        f"w_rec = {test.recovered_j:.0f} J matches the {test.deficit_j:.0f} J spent within the "
        f"{test.saturation_margin_j:.0f} J noise margin" in warning
    )


def test_errors_do_not_name_the_file_themselves():
    """The caller names the file once (the CLI and the lab-test service prefix it)."""
    power = np.full(1800, 100.0)
    with pytest.raises(InputError) as refused:
        _analyse(14, np.arange(1800.0), power, label="flat.csv")
    assert str(refused.value).startswith("no effort above CP")


@pytest.mark.parametrize(
    ("p_adj_w", "words"),
    [
        # 230 W at 80 W, 220 W at 160 W: a = −10/80, harder riding would recover faster
        ((230.0, 220.0), "fitted a = -0.125 lies outside 0 to 1"),
        # 255 W at 80 W, 260 W at 160 W: a = 5/80, b = 250 W ≥ CP, no recovery even at 0 W
        ((255.0, 260.0), "fitted b = 250.0 W lies outside 0 W to CP (242 W)"),
    ],
)
def test_a_line_that_is_no_recovery_model_is_refused(p_adj_w, words):
    time_s, power = _noiseless(14, 160, 120)
    test = _analyse(14, time_s, power)
    tests = [
        dataclasses.replace(test, recovery_power_w=p_w, adjusted_power_w=adjusted_w)
        for p_w, adjusted_w in zip((80.0, 160.0), p_adj_w, strict=True)
    ]
    fit = fit_recovery_model(tests)
    assert fit.recovery_a is None and fit.recovery_b_w is None
    assert words in fit.reason


def test_real_rides_and_exercise_tests_are_not_interval_tests(shared_data):
    """Read as Sub 14's interval tests, every real file is refused: before, six rides gave
    w_rec down to −7496 J and a line of a = −1.25."""
    from pacinglab.io import power_1hz, read_activity

    files = sorted((shared_data / "rides").iterdir()) + sorted((shared_data / "tests").iterdir())
    for path in files:
        time_s, power = power_1hz(read_activity(path))
        with pytest.raises(InputError, match=r"not an interval test|no effort above CP|recovery"):
            _analyse(14, time_s, power, label=path.name)


# --- the checks of one test's numbers, each at a figure worked out from the protocol -------


@pytest.mark.parametrize(
    ("parameters", "message"),
    [
        ({"cp_w": 0.0}, "CP must be a positive number of watts, got 0.0"),
        ({"cp_w": math.nan}, "CP must be a positive number of watts, got nan"),
        ({"awc_j": 0.0}, "AWC must be a positive number of joules, got 0.0"),
        ({"awc_j": math.inf}, "AWC must be a positive number of joules, got inf"),
        ({"alpha_per_s": 0.0}, "alpha must be a positive rate in 1/s, got 0.0"),
        ({"alpha_per_s": math.nan}, "alpha must be a positive rate in 1/s, got nan"),
    ],
)
def test_each_athlete_parameter_out_of_range_is_refused_by_name(parameters, message):
    time_s, power = _noiseless(14, 160, 120)
    given = {"cp_w": 242.0, "awc_j": 7841.0, "alpha_per_s": 0.0441} | parameters
    with pytest.raises(InputError) as refused:
        analyse_interval_test(time_s, power, **given)
    assert str(refused.value) == message


def test_a_cp4_interval_that_spends_more_than_awc_is_refused():
    """Sub 14's CP4 interval spends 120 s · 7841/240 W = 3920.5 J: more than an AWC of 3000 J."""
    time_s, power = _noiseless(14, 160, 120)
    with pytest.raises(
        InputError,
        match=r"the CP4 interval \(120 s at 275 W\) spent 392[01] J above CP, outside 0 to AWC "
        r"\(3000 J\): the protocol's 2 min at CP4 = 254 W spend half of AWC",
    ):
        analyse_interval_test(time_s, power, cp_w=242.0, awc_j=3000.0, alpha_per_s=0.0441)


def test_a_cp4_interval_that_spends_exactly_awc_passes_that_check():
    """AWC = the deficit itself is inside 0 to AWC; the test then fails the next check (the
    all-out spends the true 7841 J tank, so w_rec = 7841 + 858 − 3920.5 J exceeds the deficit)."""
    time_s, power = _noiseless(14, 160, 120)
    deficit_j = float((power - 242.0)[600:720].sum())
    with pytest.raises(InputError, match=r"w_rec = 477[89] J, 858 J more than the 392[01] J"):
        analyse_interval_test(time_s, power, cp_w=242.0, awc_j=deficit_j, alpha_per_s=0.0441)


@pytest.mark.parametrize(("awc_j", "warned"), [(5000.0, True), (5300.0, False), (8080.0, False)])
def test_a_deficit_far_from_half_of_awc_is_warned_about(awc_j, warned):
    """The 3920.5 J of Sub 14's CP4 interval against AWC/2: 1420.5 J off 2500 J is more than a
    quarter of 5000 J (1250 J); 1270.5 J off 2650 J is less than a quarter of 5300 J (1325 J);
    AWC 8080 J leaves w_rec = 4.6 J, inside the ±80.8 J margin around 0, which is accepted.
    60 s at 200 W recover 60 · (242 − 0.0772 · 200 − 222.5) = 243.6 J, so w_rec =
    7841 + 243.6 − AWC stays between 0 and the deficit and neither test is refused."""
    time_s, power = _noiseless(14, 200, 60)
    test = analyse_interval_test(time_s, power, cp_w=242.0, awc_j=awc_j, alpha_per_s=0.0441)
    assert test.recovered_j == pytest.approx(7841.0 + 243.6 - awc_j, abs=0.5)
    assert not test.saturated
    far = [w for w in test.warnings if "far from the AWC/2" in w]
    if warned:
        (warning,) = far
        assert re.fullmatch(
            r"the CP4 interval spent 392[01] J above CP, far from the AWC/2 = 2500 J the "
            r"protocol plans; check CP and AWC",
            warning,
        )
    else:
        assert far == []


def test_an_all_out_that_leaves_a_tenth_of_awc_is_warned_about():
    """With alpha 0.01/s a 60 s all-out leaves (3920.5 + 858) J · e^(−0.01 · effort-seconds)
    in the tank, over a tenth of 7841 J: the residual estimate is exact for the exponential and
    the warning gives it."""
    p = TABLE_II[14]
    time_s, power = synthetic_interval_test(
        p["cp_w"],
        p["awc_j"],
        0.01,
        p["recovery_a"],
        p["recovery_b_w"],
        recovery_power_w=160,
        recovery_s=120,
        seed=0,
        noise_w=0.0,
        all_out_shortfall=0.0,
        meter_resolution_w=0.0,
        all_out_s=60,
    )
    effort_s = sum(RAMP_UP_FRACTIONS) + 60 - len(RAMP_UP_FRACTIONS)
    left_j = (p["awc_j"] / 2 + 120 * 7.1478) * math.exp(-0.01 * effort_s)
    test = analyse_interval_test(time_s, power, cp_w=242.0, awc_j=7841.0, alpha_per_s=0.01)
    assert test.residual_j == pytest.approx(left_j, rel=1e-3)
    assert f"the all-out ends with about {left_j:.0f} J of 7841 J left" in " ".join(test.warnings)
    assert test.recovered_j == pytest.approx(120 * 7.1478, abs=0.5)


def test_a_cp_of_half_a_watt_or_an_awc_of_half_a_joule_is_positive():
    """0.5 W and 0.5 J pass the positivity checks; the test then fails the protocol's."""
    time_s, power = _noiseless(14, 160, 120)
    with pytest.raises(InputError, match=r"^this is not an interval test: power stays above CP"):
        analyse_interval_test(time_s, power, cp_w=0.5, awc_j=7841.0, alpha_per_s=0.0441)
    with pytest.raises(InputError, match=r"spent 392[01] J above CP, outside 0 to AWC \(0 J\)"):
        analyse_interval_test(time_s, power, cp_w=242.0, awc_j=0.5, alpha_per_s=0.0441)


def test_the_saturation_margin_is_three_sigmas_of_the_hard_seconds_or_a_hundredth_of_awc():
    """Noiseless: no scatter, so the margin is 1 % of 7841 J. With 2 W of noise the scatter
    of the CP4 seconds (std of first differences / √2, about 2 W) over the 120 + 180 hard
    seconds gives 3 · 2 W · √300 ≈ 104 J, more than the 78 J floor."""
    time_s, power = _noiseless(14, 160, 120)
    assert _analyse(14, time_s, power).saturation_margin_j == pytest.approx(78.41, rel=1e-12)
    time_s, power = _interval_test(14, 160, 120, seed=5, noise_w=2.0, meter_resolution_w=0.0)
    test = _analyse(14, time_s, power)
    scatter_w = float(np.std(np.diff(power[600:720]))) / math.sqrt(2.0)
    n_hard_s = (test.cp4_end_s - test.cp4_start_s) + (test.all_out_end_s - test.all_out_start_s)
    assert scatter_w == pytest.approx(2.0, rel=0.2)
    assert test.saturation_margin_j == pytest.approx(3 * scatter_w * math.sqrt(n_hard_s))
    assert test.saturation_margin_j > 90.0


def test_the_analysis_reports_the_phases_and_sums_it_found():
    """Noiseless Sub 14, 600 s warm-up, 120 s at CP4 = 242 + 7841/240 W, 120 s at 160 W:
    the all-out spends what is left, 7841 − 3920.5 + 857.7 J, less the few joules the residual
    estimate finds at its end. to_dict gives lists for the tuples."""
    time_s, power = _noiseless(14, 160, 120)
    test = _analyse(14, time_s, power, label="sub14.csv")
    assert test.label == "sub14.csv" and test.alpha_per_s == 0.0441
    assert test.cp4_power_w == pytest.approx(242.0 + 7841.0 / 240, abs=1e-9)
    assert (test.recovery_start_s, test.recovery_end_s) == (720.0, 840.0)
    assert test.all_out_work_above_cp_j + test.residual_j == pytest.approx(
        7841.0 - 3920.5 + 120 * 7.1478, abs=0.5
    )
    assert 0.0 < test.residual_j < 5.0
    assert test.to_dict()["warnings"] == list(test.warnings)
    assert test.to_dict()["label"] == "sub14.csv"
    without = _analyse(14, time_s, power, with_alpha=False)
    assert without.alpha_per_s is None
    assert without.warnings[0].startswith("no alpha given, so the all-out")
    fit = fit_recovery_model([test, _analyse(14, *_noiseless(14, 80, 120), label="b.csv")])
    point = fit.to_dict()["points"][0]
    assert point["labels"] == ["b.csv"] and point["recovery_durations_s"] == [120.0]


def _blocks(*blocks: tuple[int, float]) -> tuple[np.ndarray, np.ndarray]:
    """A 1 Hz record of (seconds, watts) blocks."""
    power = np.concatenate([np.full(seconds, watts) for seconds, watts in blocks])
    return np.arange(power.size, dtype=float), power


@pytest.mark.parametrize(
    ("time_s", "power_w", "message"),
    [
        (
            np.arange(1800.0),
            np.full(1799, 150.0),
            "time (1800 values) and power (1799 values) must be two 1-D series of the same length",
        ),
        (
            np.arange(1800.0),
            np.where(np.isin(np.arange(1800), (700, 800)), np.nan, 150.0),
            "power at 700 s is not a number: resample with power_1hz, which fills gaps with 0 W",
        ),
        # two seconds are a 1 Hz series; they hold no effort above CP
        (
            np.arange(2.0),
            np.full(2, 150.0),
            "no effort above CP (242 W) lasting 30 s or more: the interval test needs 2 min at "
            "CP4 = 275 W after the warm-up",
        ),
    ],
)
def test_a_record_that_is_no_1_hz_power_series_is_refused_with_its_fault(time_s, power_w, message):
    with pytest.raises(InputError) as refused:
        analyse_interval_test(time_s, power_w, cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
    assert str(refused.value) == message


def test_the_cp4_power_in_the_no_effort_message_is_cp_plus_awc_over_240():
    """CP 241.9 W + 7841 J / 240 s = 274.57 W, which rounds to 275 W (over 241 s: 274.4 W)."""
    time_s, power = _blocks((1800, 150.0))
    with pytest.raises(InputError, match=r"needs 2 min at CP4 = 275 W after the warm-up$"):
        analyse_interval_test(time_s, power, cp_w=241.9, awc_j=7841.0)


@pytest.mark.parametrize(
    ("hard_s", "message"),
    [
        # 270 s = 2 · 120 s + the 30 s shortest recovery: could still be a CP4 interval
        (
            270,
            "no all-out effort above CP (242 W) after the CP4 interval that ends at 870 s: the "
            "record must include the 3-minute all-out",
        ),
        (
            271,
            "this is not an interval test: power stays above CP (242 W) for 271 s without a "
            "break, where the protocol (Fig. 4) rides 2 min at CP4 and then recovers below CP "
            "before the all-out",
        ),
    ],
)
def test_one_effort_longer_than_two_cp4_intervals_and_a_recovery_is_no_interval_test(
    hard_s, message
):
    time_s, power = _blocks((600, 150.0), (hard_s, 300.0), (600, 150.0))
    with pytest.raises(InputError) as refused:
        analyse_interval_test(time_s, power, cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
    assert str(refused.value) == message


@pytest.mark.parametrize(
    ("efforts", "starts"), [(6, "60, 63, 66, 69, 72, 75"), (7, "60, 63, 66, 69, 72, 75, …")]
)
def test_many_efforts_are_listed_by_their_first_six_starting_minutes(efforts, starts):
    """After 60 min easy, efforts of 60 s every 3 min: the message lists six starts."""
    time_s, power = _blocks((3600, 150.0), *[(60, 300.0), (120, 150.0)] * efforts)
    with pytest.raises(InputError) as refused:
        analyse_interval_test(time_s, power, cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
    assert str(refused.value) == (
        f"this is not an interval test: it holds {efforts} efforts above CP (242 W) of 30 s or "
        f"more (starting at minutes {starts}), where the protocol (Fig. 4) has two: 2 min at CP4 "
        "and, after a recovery below CP, a 3-minute all-out"
    )


@pytest.mark.parametrize(("all_out_s", "accepted"), [(240, True), (241, False)])
def test_an_all_out_of_up_to_240_s_is_accepted(all_out_s, accepted):
    p = TABLE_II[14]
    time_s, power = synthetic_interval_test(
        p["cp_w"],
        p["awc_j"],
        p["alpha_per_s"],
        p["recovery_a"],
        p["recovery_b_w"],
        recovery_power_w=160,
        recovery_s=120,
        seed=0,
        noise_w=0.0,
        all_out_shortfall=0.0,
        meter_resolution_w=0.0,
        all_out_s=all_out_s,
    )
    if accepted:
        assert _analyse(14, time_s, power).all_out_end_s == 840.0 + 240.0
    else:
        with pytest.raises(InputError) as refused:
            _analyse(14, time_s, power)
        assert str(refused.value) == (
            "this is not an interval test: its last effort above CP (242 W) lasts 241 s, where "
            "the protocol ends with a 3-minute all-out (Fig. 4; 60–240 s above CP accepted)"
        )


@pytest.mark.parametrize(("first_w", "first_shown_w"), [(300.0, 300), (305.5, 306)])
def test_an_all_out_must_fade_by_5_w_or_2_percent_over_its_first_and_last_30_s(
    first_w, first_shown_w
):
    """A 300 W all-out with a 600 W second just after its first 30 s and just before its last
    30 s: the means of those 30 s are 300 W (and 305.5 W), a fade of 0 W (5.5 W) under the
    2 % of 300 W = 6 W an all-out must lose."""
    time_s, power = _noiseless(14, 160, 120)
    power = power.copy()
    power[840:1020] = 300.0
    power[840:870] = first_w
    power[[870, 989]] = 600.0
    with pytest.raises(InputError) as refused:
        _analyse(14, time_s, power)
    assert (
        f"does not fade as an all-out does (first 30 s {first_shown_w} W, last 30 s 300 W)"
        in str(refused.value)
    )


def _at_points(points: list[tuple[float, float]], **fields) -> list[IntervalTestAnalysis]:
    """Sub 14's noiseless 160 W test, once for each (recovery power, adjusted power), all
    unsaturated: the points of the line that `fit_recovery_model` fits, set by hand."""
    test = _analyse(14, *_noiseless(14, 160, 120))
    return [
        dataclasses.replace(
            test, recovery_power_w=p_w, adjusted_power_w=adjusted_w, label=f"{p_w:.0f} W", **fields
        )
        for p_w, adjusted_w in points
    ]


def test_the_same_cp_is_the_same_to_a_tenth_of_a_watt_and_the_same_awc_to_a_joule():
    """The CP check compares CPs rounded to 0.1 W (242.04 is 242.0; 242.3 is another CP, which
    rounding to whole watts would let through), the AWC check AWCs rounded to 1 J (7841.4 is
    7841; 7851 is another AWC), and each refusal lists the values it found."""
    first, second = _at_points([(80.0, 230.0), (160.0, 235.0)])
    same = fit_recovery_model([first, dataclasses.replace(second, cp_w=242.04, awc_j=7841.4)])
    # the line through (80, 230) and (160, 235): a = 5/80, b = 230 − 5 = 225 W
    assert (same.recovery_a, same.recovery_b_w) == pytest.approx((0.0625, 225.0))
    with pytest.raises(InputError) as refused:
        fit_recovery_model([first, dataclasses.replace(second, cp_w=242.3)])
    assert str(refused.value) == (
        "the tests were analysed with different CP ([242.0, 242.3] W) or AWC ([7841] J): "
        "analyse every test of one rider with the same CP and AWC"
    )
    with pytest.raises(InputError) as refused:
        fit_recovery_model([first, dataclasses.replace(second, awc_j=7851.0)])
    assert "different CP ([242.0] W) or AWC ([7841, 7851] J)" in str(refused.value)


def test_one_recovery_power_and_nothing_dropped_says_only_that():
    """Two tests 3 W apart are one recovery power (within 5 W, their mean 161.5 W), and with
    no saturated test there is nothing dropped to mention."""
    fit = fit_recovery_model(_at_points([(160.0, 233.0), (163.0, 234.0)]))
    assert fit.recovery_a is None
    assert fit.reason == (
        "only one recovery power (162 W) left; a and b need tests at two or more recovery "
        "powers: add a shorter or harder recovery"
    )
    assert [point.n_tests for point in fit.points] == [2]
    assert fit.points[0].adjusted_power_w == 233.5
    # exactly 5 W apart is still within 5 W: one power, at 162.5 W
    five_apart = fit_recovery_model(_at_points([(160.0, 233.0), (165.0, 234.0)]))
    assert [point.recovery_power_w for point in five_apart.points] == [162.5]


def test_r_squared_of_three_points_of_little_spread_and_none_without_spread():
    """R² = 1 − SSR/SST (scipy's linregress computes r² independently) also when the adjusted
    powers spread by under 1 W² (SST 0.127 W² here); with no spread at all R² is undefined
    (None) while the line is flat: a = 0 and b = 200 W to round-off (polyfit's a is 6e-16 for
    these powers, inside 0 to 1)."""
    p_w, adjusted_w = (80.0, 160.0, 240.0), (200.0, 200.5, 200.2)
    fit = fit_recovery_model(_at_points(list(zip(p_w, adjusted_w, strict=True))))
    line = linregress(p_w, adjusted_w)
    assert fit.r_squared == pytest.approx(line.rvalue**2, rel=1e-9)
    assert 0.1 < fit.r_squared < 0.2  # 0.142
    flat = fit_recovery_model(_at_points([(100.0, 200.0), (150.0, 200.0), (200.0, 200.0)]))
    assert flat.r_squared is None
    assert flat.recovery_a == pytest.approx(0.0, abs=1e-12)
    assert flat.recovery_b_w == pytest.approx(200.0, abs=1e-9)
    assert flat.rms_residual_w == pytest.approx(0.0, abs=1e-9)


def test_a_refused_line_keeps_its_points_r_squared_and_residual():
    """A line falling with power (a < 0) is no recovery model, but the fit still reports its
    three points, the line's R² (linregress) and RMS residual, the tests and their warnings."""
    p_w, adjusted_w = (80.0, 160.0, 240.0), (230.0, 226.0, 219.0)
    tests = _at_points(list(zip(p_w, adjusted_w, strict=True)), warnings=("a warning",))
    fit = fit_recovery_model(tests)
    assert fit.recovery_a is None and fit.recovery_b_w is None
    assert fit.reason == (
        "the fitted a = -0.069 lies outside 0 to 1 (the tests' adjusted powers do not lie on a "
        "recovery line: with a below 0 harder riding would recover faster); check CP and AWC, "
        "and that every file is an interval test"
    )
    line = linregress(p_w, adjusted_w)
    assert fit.r_squared == pytest.approx(line.rvalue**2, rel=1e-9)
    residual_w = np.array(adjusted_w) - (line.slope * np.array(p_w) + line.intercept)
    assert fit.rms_residual_w == pytest.approx(math.sqrt(np.mean(residual_w**2)), rel=1e-9)
    assert [point.recovery_power_w for point in fit.points] == list(p_w)
    assert fit.tests == tuple(tests)
    assert fit.warnings == ("a warning",) * 3


def test_a_line_that_recovers_nothing_below_cp_says_from_which_power():
    """a = 0.5, b = 130 W (through (80, 170) and (160, 210)): a·CP + b = 251 W > CP, so
    between (CP − b)/a = 224 W and CP the model recovers nothing and still drains AWC. The line
    through (80, 170) and (160, 200), a = 0.375, b = 140 W, meets CP at 272 W, above CP: no
    warning."""
    fit = fit_recovery_model(_at_points([(80.0, 170.0), (160.0, 210.0)]))
    assert (fit.recovery_a, fit.recovery_b_w) == pytest.approx((0.5, 130.0))
    assert fit.warnings == (
        "the fitted model recovers nothing above 224 W (a·P + b ≥ CP there), so riding "
        "between 224 W and CP (242 W) still drains AWC",
    )
    below = fit_recovery_model(_at_points([(80.0, 170.0), (160.0, 200.0)]))
    assert (below.recovery_a, below.recovery_b_w) == pytest.approx((0.375, 140.0))
    assert below.warnings == ()


def test_a_line_rising_faster_than_power_is_refused():
    """Through (80, 120) and (160, 240): a = 1.5, P_adj rising faster than P itself, which no
    recovery model does (Eq. 4 needs a < 1)."""
    fit = fit_recovery_model(_at_points([(80.0, 120.0), (160.0, 240.0)]))
    assert fit.recovery_a is None
    assert fit.reason.startswith("the fitted a = 1.500 lies outside 0 to 1")


@pytest.mark.parametrize(
    ("a", "b_w", "refused"),
    [
        (0.0, 200.0, None),  # a = 0: recovery the same at every power below CP
        (1.0, 200.0, "the fitted a = 1.000 lies outside 0 to 1"),
        (0.5, 0.0, None),  # b = 0 W, the range's low end
        (0.5, 242.0, "the fitted b = 242.0 W lies outside 0 W to CP (242 W)"),  # b = CP
    ],
)
def test_the_recovery_line_s_range_ends(a, b_w, refused):
    """Eq. (4)'s ranges at their ends (CP 242 W): 0 ≤ a < 1 and 0 W ≤ b < CP. (b's high end,
    700 W, is CP's too, so b = 700 W always meets b ≥ CP.)"""
    reason = implausible_line(a, b_w, 242.0)
    if refused is None:
        assert reason is None
    else:
        assert reason.startswith(refused)


@pytest.mark.parametrize(
    ("cp4_s", "accepted"), [(90, True), (89, False), (150, True), (151, False)]
)
def test_a_cp4_interval_of_90_to_150_s_is_accepted(cp4_s, accepted):
    """Sub 14's noiseless test (CP4 from 600 to 720 s) with its CP4 interval cut to 90 s or
    stretched to 150 s, the ends of the accepted range, and one second beyond each; its power
    CP + AWC/(2·duration) spends half of AWC, as 2 min at CP4 do, so the rest of the test is
    unchanged."""
    time_s, power_w = _noiseless(14, 160, 120)
    power_w = power_w.copy()
    power_w[720 - 150 : 600] = power_w[0]  # the warm-up's power
    power_w[600:720] = power_w[0]
    power_w[720 - cp4_s : 720] = 242.0 + 7841.0 / (2 * cp4_s)
    if accepted:
        test = _analyse(14, time_s, power_w)
        assert (test.cp4_start_s, test.cp4_end_s) == (720.0 - cp4_s, 720.0)
        assert test.deficit_j == pytest.approx(7841.0 / 2, rel=1e-12)
    else:
        with pytest.raises(InputError) as refused:
            _analyse(14, time_s, power_w)
        assert f"its first effort above CP (242 W) lasts {cp4_s} s" in str(refused.value)


# --- an all-out that wavers around CP, a recovery that drains, a ramp test ----------------


def _waver_w(*blocks: tuple[int, float]) -> np.ndarray:
    """Offsets from CP of (seconds, watts) blocks, the watts alternating in sign each second
    from the sign given: (4, 3.0) is +3, −3, +3, −3."""
    return np.concatenate(
        [watts * np.where(np.arange(seconds) % 2 == 0, 1.0, -1.0) for seconds, watts in blocks]
    )


def test_an_all_out_that_fades_to_cp_and_wavers_around_it_is_one_effort():
    """Sub 14's noiseless test (all-out 840-1020 s) whose last 70 s waver around CP: 10 s of
    ±2 W, a 14 s dip 3 W under CP, then 46 s of ∓3 W. The dip lasts over the 10 s a hard phase
    keeps, so the 46 s after it once made a third effort ("holds 3 efforts above CP"). A dip
    shorter than the shortest recovery (30 s) whose power stays within 10 W of CP is noise
    around CP, not a recovery: the all-out runs on to its last second above CP (1019 s, the
    46 s ending on +3 W), and its work above CP is the first 110 s as simulated plus the
    waver: 10 s summing to 0, the dip's 14 · −3 = −42 J and 23 pairs of −3 + 3 W."""
    time_s, power = _noiseless(14, 160, 120)
    power = power.copy()
    waver_w = np.concatenate((_waver_w((10, 2.0)), np.full(14, -3.0), _waver_w((46, -3.0))))
    power[950:1020] = 242.0 + waver_w
    test = _analyse(14, time_s, power)
    assert (test.all_out_start_s, test.all_out_end_s) == (840.0, 1020.0)
    spent_before_waver_j = float(np.sum(power[840:950] - 242.0))
    assert test.all_out_work_above_cp_j == pytest.approx(spent_before_waver_j - 42.0)
    # the last 60 s (the dip and the 46 s) sum to −42 J: nothing is left in the tank
    assert test.residual_j == 0.0
    assert test.recovered_j == pytest.approx(test.deficit_j + test.all_out_work_above_cp_j - 7841.0)


def test_a_dip_near_cp_of_30_s_or_a_deeper_short_dip_still_ends_an_effort():
    """The merging is only for dips that cannot be a recovery: 30 s 3 W under CP are the
    shortest recovery the analysis accepts (a third effort follows), and 14 s at 20 W under CP
    are no noise around CP (the recovery between the all-out and the effort after it lasts
    14 s, too short)."""
    time_s, power = _noiseless(14, 160, 120)
    power = power.copy()
    power[950:1020] = 242.0 + np.concatenate((np.full(30, -3.0), _waver_w((40, 3.0))))
    with pytest.raises(InputError, match=r"holds 3 efforts above CP"):
        _analyse(14, time_s, power)
    power[950:1020] = 242.0 + np.concatenate(
        (_waver_w((10, 2.0)), np.full(14, -20.0), _waver_w((46, -3.0)))
    )
    with pytest.raises(InputError, match=r"holds 3 efforts above CP"):
        _analyse(14, time_s, power)


def test_a_third_effort_is_refused_also_when_the_meter_noise_makes_the_all_out_waver():
    """A 60 s surge at 400 W in the warm-up of a test whose meter adds 4 W of noise to each
    second (the all-out's last minute wavers around CP): still three efforts, the surge, the
    CP4 interval and the all-out, at minutes 3, 10 and 18 (6 min at 163 W)."""
    p = TABLE_II[14]
    time_s, power = synthetic_interval_test(
        p["cp_w"],
        p["awc_j"],
        p["alpha_per_s"],
        p["recovery_a"],
        p["recovery_b_w"],
        recovery_power_w=163.0,
        recovery_s=360,
        seed=4,
        noise_w=0.0,
        meter_noise_w=4.0,
    )
    power = power.copy()
    power[200:260] = 400.0
    with pytest.raises(
        InputError, match=r"holds 3 efforts above CP \(242 W\) .* minutes 3, 10, 18\)"
    ):
        _analyse(14, time_s, power)


@pytest.mark.parametrize("recovery_s", [120, 360, 900])
def test_a_recovery_where_a_p_plus_b_exceeds_cp_drains_the_tank_as_eq_3_says(recovery_s):
    """Sub 12 (a 0.1176, b 196.5 W, CP 217 W) recovering midway between his P_GET of 173 W and
    CP, at 195 W: a·P + b = 219.43 W > CP, so Eq. (3) drains the tank by 2.432 J each second
    and w_rec = −2.432 J · T_rec exactly in a noiseless test (P_adj = 219.43 W, above CP)."""
    p = TABLE_II[12]
    rate_w = p["cp_w"] - (p["recovery_a"] * 195.0 + p["recovery_b_w"])
    assert rate_w == pytest.approx(-2.432)
    test = _analyse(12, *_noiseless(12, 195.0, recovery_s))
    assert test.recovered_j == pytest.approx(rate_w * recovery_s, rel=1e-6)
    assert test.adjusted_power_w == pytest.approx(219.432, abs=1e-3)
    assert not test.saturated


def test_recoveries_that_drain_and_refill_the_tank_give_sub_12_s_line():
    """Sub 12's noiseless tests at 80 W (2 min), 0.9·173 = 155.7 W and 195 W (2, 6 and 15 min
    each) all lie on P_adj = a·P + b, those at 195 W above CP: the fit returns Table II's
    a and b, and warns that between (CP − b)/a = 174 W and CP the model drains AWC."""
    p = TABLE_II[12]
    protocol = [(80.0, 120)] + [(pw, s) for pw in (155.7, 195.0) for s in (120, 360, 900)]
    fit = fit_recovery_model([_analyse(12, *_noiseless(12, pw, s)) for pw, s in protocol])
    assert fit.reason is None
    assert fit.recovery_a == pytest.approx(p["recovery_a"], abs=1e-7)
    assert fit.recovery_b_w == pytest.approx(p["recovery_b_w"], abs=1e-5)
    assert "recovers nothing above 174 W" in " ".join(fit.warnings)


@pytest.mark.parametrize(("awc_j", "refused"), [(10240.0, False), (10270.0, True)])
def test_a_recovery_below_cp_may_drain_at_most_5_percent_of_cp(awc_j, refused):
    """Sub 14's noiseless 160 W, 2 min test read with a larger AWC: the all-out spends the
    true tank, so w_rec = 3920.5 + 4778.2 − AWC = 8698.7 J − AWC. A recovery below CP may
    drain up to 5 % of CP (12.1 W, 1452 J in 120 s) beyond the noise margin (1 % of AWC when
    noiseless): the limit is 1452 + 0.01·AWC, which AWC 10240 J (w_rec −1541 J, limit 1554 J)
    stays inside and AWC 10270 J (−1571 J, limit 1555 J) exceeds."""
    time_s, power = _noiseless(14, 160, 120)
    given = {"cp_w": 242.0, "awc_j": awc_j, "alpha_per_s": 0.0441}
    if not refused:
        test = analyse_interval_test(time_s, power, **given)
        assert test.recovered_j == pytest.approx(8698.7 - awc_j, abs=0.5)
        return
    with pytest.raises(InputError) as refusal:
        analyse_interval_test(time_s, power, **given)
    assert re.fullmatch(
        r"the tank lost 157\d J during a recovery ridden below CP \(120 s at 160 W\), 13\.1 W "
        r"on average: more than a recovery below CP can drain \(Eq\. \(3\); at most 5 % of CP, "
        r"12\.1 W\) and the 103 J noise margin, so the all-out did not empty what was left; "
        r"check CP and AWC, or that the all-out was ridden all-out",
        str(refusal.value),
    )


def test_a_ramp_test_is_no_interval_test_whatever_the_cp(shared_data):
    """The BSX ramp test (80 W rising to 313 W, ended at exhaustion) once gave a different
    reason for each CP: 'the recovery lasts 13 s' at 242 W, '3 efforts above CP' at 243 W,
    'power stays above CP for 766 s' at 241.94 W. Its power never falls back after it rose,
    which needs no CP to see, so every CP gets that one reason. The watts in it are the
    record's hardest 2 min and the easiest 30 s before them (rolling means, computed here)."""
    from pacinglab.io import power_1hz, read_activity

    time_s, power = power_1hz(read_activity(shared_data / "tests" / "bsx-ramp-test-fitcsv.csv"))
    means_2min_w = np.convolve(power, np.ones(120) / 120, "valid")
    means_30s_w = np.convolve(power, np.ones(30) / 30, "valid")
    hardest = int(np.argmax(means_2min_w))
    easiest_w = means_30s_w[: hardest - 29].min()
    reasons = set()
    for cp_w in (150.0, 200.0, 241.94, 242.0, 243.0, 260.0, 300.0, 400.0):
        with pytest.raises(InputError) as refusal:
            analyse_interval_test(time_s, power, cp_w=cp_w, awc_j=7841.0, alpha_per_s=0.0441)
        reasons.add(str(refusal.value))
    assert reasons == {
        f"this is not an interval test: its power rises (from {easiest_w:.0f} W over its "
        f"easiest 30 s to {means_2min_w[hardest]:.0f} W over its hardest 2 min) and never falls "
        "back: no 30 s of it lie 10 % or more below an earlier 2 min, so it holds no recovery; "
        "an interval test (Fig. 4) rides 2 min at CP4, recovers below CP for 2–15 min, then "
        "rides a 3-minute all-out"
    }


# --- the paper's nine interval tests (Fig. 4) and the fit's standard errors -----------------


@pytest.mark.parametrize("subject", [6, 12, 14])
def test_the_nine_fig4_tests_of_each_subject_give_its_a_and_b(subject):
    """The paper's protocol: nine interval tests per rider, recovering at 80 W, 0.9·P_GET and
    midway between P_GET and CP for 2, 6 and 15 min (tests/support/synthetic_intervals.py), each
    second with 3-5 W of meter noise. The fit is per athlete: `fit_recovery_model` averages
    P_adj over each rider's tests at one recovery power and fits one line through the three
    points (Fig. 6), so it is checked over each subject's nine tests. The simulation follows
    Table II's a and b exactly, so the fit must return them within the calibration's
    tolerances, a ± 0.01 and b ± 3 W. The noise of w_rec is sigma·√(300 hard seconds), 87 J at
    5 W: 0.7 W of P_adj for a 2 min test, the only one at 80 W that does not refill the tank.
    Over 400 seeds (benchmarks/calibration_accuracy.py) the fitted a scatters by 0.0041-0.0055
    and b by 0.86-0.97 W, so the tolerances are 1.8-2.4 and 3.1-3.5 of those standard
    deviations: a meets its tolerance for 93.5-98 % of seeds, b for 99.5-100 %; the seeds
    here are the subject numbers. Every test whose recovery refilled the tank
    (T·(CP − a·P − b) ≥ AWC/2) is left out."""
    p = TABLE_II[subject]
    tests = fig4_interval_tests(**p, p_get_w=FIG4_P_GET_W[subject], seed=subject)
    assert len(tests) == 9
    assert all(FIG4_NOISE_W[0] <= t.noise_w <= FIG4_NOISE_W[1] for t in tests)
    analyses = [
        _analyse(subject, t.time_s, t.power_w, label=f"{t.recovery} {t.recovery_s} s")
        for t in tests
    ]
    for test, analysis in zip(tests, analyses, strict=True):
        if _truly_saturated(subject, test.recovery_power_w, test.recovery_s):
            assert analysis.saturated, analysis.label
    fit = fit_recovery_model(analyses)
    assert len(fit.points) == 3
    assert fit.recovery_a == pytest.approx(p["recovery_a"], abs=A_TOLERANCE)
    assert fit.recovery_b_w == pytest.approx(p["recovery_b_w"], abs=B_TOLERANCE_W)


def test_sub_12_s_midway_recovery_drains_the_tank_in_every_fig4_test():
    """Sub 12's midway power, (173 + 217)/2 = 195 W, drains 2.43 J each second (Eq. (3)):
    w_rec ≈ −292, −875 and −2189 J after 2, 6 and 15 min, within the noise of the sums
    (sigma·√300 ≈ 87 J at 5 W, so ± 4 of those: 350 J)."""
    p = TABLE_II[12]
    tests = fig4_interval_tests(**p, p_get_w=FIG4_P_GET_W[12], seed=12)
    for test in tests:
        if test.recovery != "midway":
            continue
        assert test.recovery_power_w == 195.0
        analysis = _analyse(12, test.time_s, test.power_w)
        assert analysis.recovered_j == pytest.approx(-2.432 * test.recovery_s, abs=350.0)
        assert analysis.adjusted_power_w > p["cp_w"]


def test_standard_errors_are_those_of_ordinary_least_squares():
    """recovery_a_se and recovery_b_se_w are s·√((JᵀJ)⁻¹) of the line through the points,
    s² = SSR/(n − 2): scipy's linregress gives the same (its stderr and intercept_stderr), and
    to_dict carries them under the keys the athlete profile stores them by. Two points leave
    no residual to estimate s from: both None."""
    fit = fit_recovery_model(_noisy_protocol(14))
    p_w = np.array([point.recovery_power_w for point in fit.points])
    p_adj_w = np.array([point.adjusted_power_w for point in fit.points])
    line = linregress(p_w, p_adj_w)
    assert fit.recovery_a_se == pytest.approx(line.stderr, rel=1e-9)
    assert fit.recovery_b_se_w == pytest.approx(line.intercept_stderr, rel=1e-9)
    assert fit.recovery_a_se > 0 and fit.recovery_b_se_w > 0
    from pacinglab.athlete_profile import STANDARD_ERRORS  # the profile's keys for them

    document = fit.to_dict()
    profile_keys = (STANDARD_ERRORS["recovery_a"], STANDARD_ERRORS["recovery_b_w"])
    assert (document[profile_keys[0]], document[profile_keys[1]]) == (
        fit.recovery_a_se,
        fit.recovery_b_se_w,
    )

    two = fit_recovery_model(_at_points([(80.0, 230.0), (160.0, 235.0)]))
    assert (two.recovery_a_se, two.recovery_b_se_w) == (None, None)
    assert {"recovery_a_se": None, "recovery_b_se_w": None}.items() <= two.to_dict().items()


def test_standard_errors_match_the_spread_of_the_estimates_over_seeded_repetitions():
    """Points on a = 0.08, b = 220 W at 80, 110, ..., 230 W with N(0, 1 W) noise on each
    P_adj, 2000 seeds. Analytically the fitted a scatters by 1 W/√Sxx = 0.00797 (Sxx =
    Σ(P − P̄)² = 15750 W²) and b by 1 W·√(1/6 + P̄²/Sxx) = 1.301 W (P̄ = 155 W). The spread of the 2000
    estimates matches those within 5 % (an SD over 2000 samples is uncertain by 1/√4000 =
    1.6 %), and so does √mean(SE²) (s² is unbiased; its mean over 2000 seeds with 4 degrees
    of freedom is uncertain by √(2/4/2000) = 1.6 %, 0.8 % after the root). A refused fit has
    no standard errors."""
    powers_w = np.arange(80.0, 231.0, 30.0)
    sxx = float(np.sum((powers_w - powers_w.mean()) ** 2))
    assert sxx == pytest.approx(15750.0)
    a_sd, b_sd_w = 1.0 / math.sqrt(sxx), math.sqrt(1 / 6 + powers_w.mean() ** 2 / sxx)
    assert (a_sd, b_sd_w) == pytest.approx((0.00797, 1.301), rel=1e-3)
    rng = np.random.default_rng(2024)
    template = _at_points([(p_w, 0.0) for p_w in powers_w])
    fits = []
    for _ in range(2000):
        adjusted_w = 0.08 * powers_w + 220.0 + rng.standard_normal(powers_w.size)
        fits.append(
            fit_recovery_model(
                [
                    dataclasses.replace(t, adjusted_power_w=float(w))
                    for t, w in zip(template, adjusted_w, strict=True)
                ]
            )
        )
    a = np.array([f.recovery_a for f in fits])
    b_w = np.array([f.recovery_b_w for f in fits])
    assert np.std(a, ddof=1) == pytest.approx(a_sd, rel=0.05)
    assert np.std(b_w, ddof=1) == pytest.approx(b_sd_w, rel=0.05)
    assert math.sqrt(np.mean([f.recovery_a_se**2 for f in fits])) == pytest.approx(a_sd, rel=0.05)
    assert math.sqrt(np.mean([f.recovery_b_se_w**2 for f in fits])) == pytest.approx(
        b_sd_w, rel=0.05
    )

    refused = fit_recovery_model(_at_points([(80.0, 230.0), (160.0, 226.0), (240.0, 219.0)]))
    assert refused.recovery_a is None and (refused.recovery_a_se, refused.recovery_b_se_w) == (
        None,
        None,
    )
