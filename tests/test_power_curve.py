"""Mean-maximal power and the power-duration fits (Eq. 1 and Morton's 3-parameter model)."""

import math
import warnings

import numpy as np
import pytest
from scipy.optimize import curve_fit
from scipy.stats import linregress

from pacinglab.errors import InputError
from pacinglab.physiology.power_curve import (
    ALPHA_NOTE,
    ThreeParameterFit,
    TwoParameterFit,
    check_submaximal,
    fit_power_curve,
    mean_maximal_power,
)

from support.synthetic import synthetic_power_curve_rides

EFFORTS_2P_S = [120, 180, 300, 480, 720, 1200]
EFFORTS_3P_S = [60, 120, 180, 300, 480, 720, 1200]


def _mmp_brute_force(power_w: np.ndarray, duration_s: int) -> float:
    """Mean of every window, one by one."""
    if duration_s > power_w.size:
        return math.nan
    return max(
        float(np.mean(power_w[i : i + duration_s])) for i in range(power_w.size - duration_s + 1)
    )


def test_mean_maximal_power_matches_brute_force():
    rng = np.random.default_rng(3)
    power_w = rng.gamma(2.0, 100.0, 400)
    durations = [1, 2, 7, 30, 399, 400, 401, 1000]
    expected = [_mmp_brute_force(power_w, d) for d in durations]
    # cumulative sums of 400 values of ~200 W lose at most ~1e-10 W to rounding
    np.testing.assert_allclose(mean_maximal_power(power_w, durations), expected, rtol=1e-10)
    # longer than the ride: NaN
    assert np.isnan(mean_maximal_power(power_w, [401])[0])


def test_mmp_is_the_maximum_across_rides():
    a = np.concatenate([np.full(60, 400.0), np.full(600, 250.0)])
    b = np.full(300, 300.0)
    fit = fit_power_curve([a, b], durations_s=[60, 300, 600])
    # 60 s: ride a's 400 W; 300 s: ride b's 300 W beats a's (60·400 + 240·250)/300 = 280 W;
    # 600 s: only ride a is long enough, (60·400 + 540·250)/600 = 265 W
    assert fit.mmp_w == pytest.approx((400.0, 300.0, 265.0))


def test_two_parameter_fit_recovers_cp_and_w_prime():
    # Each effort holds exactly CP + W'/t and nothing else in the rides beats it, so the
    # best powers lie on Eq. (1) and the linear work-time fit is exact to rounding.
    rides = synthetic_power_curve_rides(250.0, 20000.0, EFFORTS_2P_S)
    fit = fit_power_curve(rides, durations_s=EFFORTS_2P_S)
    m = fit.two_parameter
    assert m.cp_w == pytest.approx(250.0, rel=1e-9)
    assert m.w_prime_j == pytest.approx(20000.0, rel=1e-9)
    assert m.durations_s == tuple(EFFORTS_2P_S)
    assert m.rms_error_w < 1e-9
    # data exactly on Eq. (1) are Morton's model with Pmax = ∞ (tau = 0): said, not hidden
    assert fit.warnings == (
        "the 3-parameter fit found no finite Pmax (the efforts follow the 2-parameter model): "
        "add maximal efforts of 1–2 min",
    )


def test_three_parameter_fit_recovers_cp_w_prime_and_pmax():
    # Efforts on Morton's curve with Pmax 900 W: the 3-parameter least squares is exact.
    rides = synthetic_power_curve_rides(280.0, 18000.0, EFFORTS_3P_S, pmax_w=900.0)
    fit = fit_power_curve(rides, durations_s=EFFORTS_3P_S)
    m = fit.three_parameter
    assert m.cp_w == pytest.approx(280.0, rel=1e-6)
    assert m.w_prime_j == pytest.approx(18000.0, rel=1e-6)
    assert m.pmax_w == pytest.approx(900.0, rel=1e-5)
    assert m.rms_error_w < 1e-6


def test_noisy_efforts_are_recovered_within_their_standard_errors():
    # 5 W of noise per second averages to 5/√t W on a t-second effort (0.14–0.46 W for
    # 2–20 min): the fitted values lie within 4 of their reported SEs of the truth.
    rides = synthetic_power_curve_rides(250.0, 20000.0, EFFORTS_2P_S, seed=5, noise_w=5.0)
    m = fit_power_curve(rides, durations_s=EFFORTS_2P_S).two_parameter
    assert abs(m.cp_w - 250.0) < 4 * m.cp_se_w
    assert abs(m.w_prime_j - 20000.0) < 4 * m.w_prime_se_j
    # the SEs themselves are of the size the noise allows: CP to well under 1 W
    assert 0 < m.cp_se_w < 1.0


def test_standard_errors_are_those_of_scipy_curve_fit():
    """The SEs of least squares, s²·(JᵀJ)⁻¹ with s² = SSR/(n − p), as scipy's `curve_fit`
    computes them independently: on work = CP·t + W' (p = 2) and on Morton's
    P = CP + W'/(t + tau) (p = 3); Pmax = CP + W'/tau's by the delta method with the gradient
    (1, 1/tau, −W'/tau²). Noisy efforts (5 W a second), so the residuals are not zero."""
    rides = synthetic_power_curve_rides(
        280.0, 18000.0, EFFORTS_3P_S, pmax_w=900.0, seed=5, noise_w=5.0
    )
    fit = fit_power_curve(rides, durations_s=EFFORTS_3P_S)
    t = np.array(EFFORTS_3P_S, dtype=float)
    mmp_w = np.array(fit.mmp_w)

    two = fit.two_parameter
    in_range = t >= 120.0
    (cp_w, w_prime_j), covariance = curve_fit(
        lambda t, cp, w: cp * t + w, t[in_range], mmp_w[in_range] * t[in_range], p0=[250, 2e4]
    )
    assert (two.cp_w, two.w_prime_j) == pytest.approx((cp_w, w_prime_j), rel=1e-9)
    assert (two.cp_se_w, two.w_prime_se_j) == pytest.approx(np.sqrt(np.diag(covariance)), rel=1e-6)

    three = fit.three_parameter
    tau_s = three.w_prime_j / (three.pmax_w - three.cp_w)
    popt, covariance = curve_fit(
        lambda t, cp, w, tau: cp + w / (t + tau), t, mmp_w, p0=[three.cp_w, three.w_prime_j, tau_s]
    )
    assert popt == pytest.approx([three.cp_w, three.w_prime_j, tau_s], rel=1e-6)
    assert (three.cp_se_w, three.w_prime_se_j) == pytest.approx(
        np.sqrt(np.diag(covariance))[:2], rel=1e-4
    )
    gradient = np.array([1.0, 1.0 / popt[2], -popt[1] / popt[2] ** 2])
    assert three.pmax_se_w == pytest.approx(math.sqrt(gradient @ covariance @ gradient), rel=1e-4)
    residual_w = popt[0] + popt[1] / (t + popt[2]) - mmp_w
    assert three.rms_error_w == pytest.approx(math.sqrt(np.mean(residual_w**2)), rel=1e-6)


def test_a_submaximal_effort_is_flagged():
    # the 5-min effort 8 % short of the curve drags the fit but stays > 3 % below it
    rides = synthetic_power_curve_rides(250.0, 20000.0, EFFORTS_2P_S, shortfall={300: 0.08})
    fit = fit_power_curve(rides, durations_s=EFFORTS_2P_S)
    assert any(w.startswith("the best 300 s") and "sub-maximal" in w for w in fit.warnings)


def test_too_few_durations_warn_and_leave_the_3_parameter_model_out():
    rides = synthetic_power_curve_rides(250.0, 20000.0, [180, 720])
    fit = fit_power_curve(rides, durations_s=[180, 720])
    # two durations fix Eq. (1) exactly: CP and W' come out, without standard errors
    assert fit.two_parameter.cp_w == pytest.approx(250.0, rel=1e-9)
    assert math.isnan(fit.two_parameter.cp_se_w)
    assert fit.three_parameter is None
    assert any(w.startswith("only 2 duration(s) between 120 and 1200 s") for w in fit.warnings)
    assert any("3-parameter model needs 4 or more" in w for w in fit.warnings)


def test_alpha_is_said_to_need_a_three_minute_test():
    rides = synthetic_power_curve_rides(250.0, 20000.0, EFFORTS_2P_S)
    fit = fit_power_curve(rides, durations_s=[*EFFORTS_2P_S, 100_000])
    assert any("needs a 3-minute all-out test" in note for note in fit.notes)
    document = fit.to_dict()
    assert document["notes"] == list(fit.notes)
    # 100 000 s is longer than every ride: no best power, None in JSON
    assert document["mmp_w"][-1] is None


def test_empty_input_is_refused():
    with pytest.raises(InputError, match="no rides given"):
        fit_power_curve([])
    with pytest.raises(InputError, match="hold no power samples"):
        fit_power_curve([np.array([])])
    with pytest.raises(InputError, match="whole seconds"):
        mean_maximal_power(np.ones(10), [0])


@pytest.mark.parametrize(
    ("power_w", "durations_s", "message"),
    [
        (
            np.ones((2, 10)),
            [5],
            "power must be a 1-D array of 1 Hz samples without NaN (use power_1hz)",
        ),
        (
            [1.0, math.nan, 1.0],
            [1],
            "power must be a 1-D array of 1 Hz samples without NaN (use power_1hz)",
        ),
        (np.ones(10), [], "durations must be a non-empty list of whole seconds"),
        (np.ones(10), [[1, 2]], "durations must be a non-empty list of whole seconds"),
    ],
)
def test_mean_maximal_power_refuses_each_fault_with_its_message(power_w, durations_s, message):
    with pytest.raises(InputError) as refused:
        mean_maximal_power(power_w, durations_s)
    assert str(refused.value) == message


def test_the_json_of_a_fit_holds_each_model_and_the_best_powers_as_numbers():
    # Eq. (1) rides of CP 250 W and W' 20 kJ: the 2-parameter fit returns them, its durations
    # as a list; a best power that exists stays a number
    rides = synthetic_power_curve_rides(250.0, 20000.0, EFFORTS_2P_S)
    fit = fit_power_curve(rides, durations_s=list(EFFORTS_2P_S))
    document = fit.to_dict()
    two = document["two_parameter"]
    assert two["cp_w"] == fit.two_parameter.cp_w == pytest.approx(250.0, rel=0.01)
    assert two["w_prime_j"] == fit.two_parameter.w_prime_j == pytest.approx(20000.0, rel=0.02)
    assert two["durations_s"] == list(fit.two_parameter.durations_s)
    assert document["mmp_w"] == [float(v) for v in fit.mmp_w]
    assert document["mmp_w"][0] == pytest.approx(250.0 + 20000.0 / EFFORTS_2P_S[0], rel=0.01)


def _block_rides(power_of, durations_s):
    """One ride per duration, `d` seconds at power_of(d): the best d-second power is power_of(d)
    for a curve that falls with duration."""
    return [np.full(d, float(power_of(d))) for d in durations_s]


def _morton_w(t, cp_w=250.0, w_prime_j=20000.0, tau_s=20.0):
    """P = CP + W'/(t + tau), tau = W'/(Pmax − CP): Pmax = 250 + 20000/20 = 1250 W."""
    return cp_w + w_prime_j / (np.asarray(t, dtype=float) + tau_s)


def test_three_durations_give_the_2_parameter_fit_with_linregress_s_standard_errors():
    """Three is enough to check the line (no warning) and to give SEs: those of the work-time
    regression work = CP·t + W' (linregress: slope CP, intercept W')."""
    durations = (120, 300, 600)
    offsets_w = {120: 2.0, 300: -3.0, 600: 1.0}
    fit = fit_power_curve(
        _block_rides(lambda d: 250.0 + 20000.0 / d + offsets_w[d], durations), durations
    )
    t = np.array(durations, dtype=float)
    line = linregress(t, np.array([250.0 + 20000.0 / d + offsets_w[d] for d in durations]) * t)
    two = fit.two_parameter
    assert (two.cp_w, two.w_prime_j) == pytest.approx((line.slope, line.intercept), rel=1e-9)
    assert two.cp_se_w == pytest.approx(line.stderr, rel=1e-9)
    assert two.w_prime_se_j == pytest.approx(line.intercept_stderr, rel=1e-9)
    assert not any("2-parameter model needs" in w for w in fit.warnings)


def test_four_durations_on_morton_s_curve_give_it_back_with_zero_standard_errors():
    """Four durations (the fewest the 3-parameter model takes) exactly on CP 250 W, W' 20 kJ,
    Pmax 1250 W: the fit returns them, and with no residual every SE is 0 (to round-off)."""
    durations = (60, 120, 300, 600)
    fit = fit_power_curve(_block_rides(_morton_w, durations), durations)
    three = fit.three_parameter
    assert (three.cp_w, three.w_prime_j, three.pmax_w) == pytest.approx(
        (250.0, 20000.0, 1250.0), rel=1e-7
    )
    assert (three.cp_se_w, three.w_prime_se_j, three.pmax_se_w) == pytest.approx(
        (0.0, 0.0, 0.0), abs=1e-3
    )
    assert fit.to_dict()["three_parameter"]["pmax_w"] == pytest.approx(1250.0, rel=1e-7)
    two = fit.two_parameter
    assert fit.summary_lines() == [
        f"2-parameter (Eq. 1, 120–600 s): CP {two.cp_w:.1f} ± {two.cp_se_w:.1f} W, "
        f"W' {two.w_prime_j:.0f} ± {two.w_prime_se_j:.0f} J, RMS error {two.rms_error_w:.1f} W",
        "3-parameter (Morton, 60–600 s): CP 250.0 ± 0.0 W, W' 20000 ± 0 J, Pmax 1250 ± 0 W, "
        "RMS error 0.0 W",
        ALPHA_NOTE,
    ]


def test_a_curve_bent_the_other_way_is_fitted_at_tau_0_without_a_finite_pmax():
    """P = 250 + 20000/(t − 20) would need tau = −20 s; tau is held at 0 or more, so the best fit
    is the 2-parameter form P = CP + W'/t on power (least squares of P on 1/t) and Pmax is
    infinite (None in JSON)."""
    durations = (60, 120, 300, 600, 1200)
    fit = fit_power_curve(_block_rides(lambda d: _morton_w(d, tau_s=-20.0), durations), durations)
    t = np.array(durations, dtype=float)
    design = np.column_stack([np.ones_like(t), 1.0 / t])
    (cp_w, w_prime_j), *_ = np.linalg.lstsq(design, _morton_w(t, tau_s=-20.0), rcond=None)
    three = fit.three_parameter
    assert (three.cp_w, three.w_prime_j) == pytest.approx((cp_w, w_prime_j), rel=1e-6)
    assert three.pmax_w == math.inf
    assert fit.to_dict()["three_parameter"]["pmax_w"] is None
    assert any("no finite Pmax" in w for w in fit.warnings)


def test_a_duration_no_ride_is_long_enough_for_has_no_best_power_and_no_warning():
    durations = (120, 300, 600, 3600)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "All-NaN slice" from the longest duration
        fit = fit_power_curve(_block_rides(_morton_w, durations[:-1]), durations)
    assert fit.mmp_w[:3] == pytest.approx(tuple(_morton_w(durations[:3])))
    assert math.isnan(fit.mmp_w[3])


def _two(cp_w: float, w_prime_j: float) -> TwoParameterFit:
    return TwoParameterFit(cp_w, w_prime_j, 1.0, 10.0, (120, 300), 1.0)


@pytest.mark.parametrize(
    ("cp_w", "w_prime_j", "warned"),
    [
        (250.0, -100.0, True),
        (250.0, 0.0, True),
        (0.0, 20000.0, True),
        (250.0, 0.5, False),
        (0.5, 20000.0, False),
    ],
)
def test_a_fit_with_no_positive_cp_or_w_prime_says_the_powers_look_sub_maximal(
    cp_w, w_prime_j, warned
):
    """CP or W' of 0 or below is no power curve; any positive values are (the best powers here
    lie on the curve, so nothing else is said)."""
    mmp_w = cp_w + w_prime_j / np.array([120.0, 300.0])
    found: list[str] = []
    check_submaximal(_two(cp_w, w_prime_j), np.array([120, 300]), mmp_w, found)
    message = (
        f"the fit gives CP {cp_w:.0f} W and W' {w_prime_j:.0f} J: the best powers do not fall "
        "with duration as maximal efforts do; they look sub-maximal"
    )
    assert found == ([message] if warned else [])


@pytest.mark.parametrize(("fraction", "warned"), [(0.969, True), (0.975, False)])
def test_a_best_power_3_percent_below_the_2_parameter_curve_looks_sub_maximal(fraction, warned):
    """CP 250 W, W' 20 kJ: the curve gives 416.7 W at 120 s; 96.9 % of it is 3.1 % below."""
    durations = np.array([120, 300])
    mmp_w = np.array([fraction * (250.0 + 20000.0 / 120.0), 250.0 + 20000.0 / 300.0])
    found: list[str] = []
    check_submaximal(_two(250.0, 20000.0), durations, mmp_w, found)
    assert len(found) == warned
    if warned:
        assert found[0].startswith("the best 120 s (404 W) is 3 % below the curve (417 W)")


def test_the_3_parameter_curve_is_the_one_a_best_power_is_compared_with():
    """Morton's curve with tau = W'/(Pmax − CP) = 20 s gives 500 W at 60 s; 253 W is 49.4 %
    below it (which reads 49 %)."""
    three = ThreeParameterFit(250.0, 20000.0, 1250.0, 1.0, 10.0, 5.0, (60, 120, 300, 600), 1.0)
    durations = np.array([60, 120, 300, 600])
    mmp_w = _morton_w(durations)
    mmp_w[0] = 253.0
    found: list[str] = []
    check_submaximal(three, durations, mmp_w, found)
    assert found == [
        "the best 60 s (253 W) is 49 % below the curve (500 W): it looks sub-maximal, and CP "
        "and W' are only as good as the hardest efforts"
    ]
