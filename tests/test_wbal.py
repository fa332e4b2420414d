"""W' balance models against analytic answers and slow, obviously-correct references."""

import functools
import json
import math

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physiology.wbal import (
    WBAL_MODELS,
    bartram_tau_s,
    mean_shortfall_below_cp_w,
    skiba_tau_s,
    w_prime_balance,
)

from support.subjects import TABLE_II

SUB14 = TABLE_II[14]
CP_W = SUB14["cp_w"]
AWC_J = SUB14["awc_j"]
A = SUB14["recovery_a"]
B_W = SUB14["recovery_b_w"]


def _balance(power_w, model):
    return w_prime_balance(
        np.asarray(power_w, dtype=float),
        cp_w=CP_W,
        awc_j=AWC_J,
        model=model,
        recovery_a=A,
        recovery_b_w=B_W,
    )


def _spend_then_rest_j(model: str) -> float:
    """The closed form of each model after 60 s at CP + 100 W then 300 s at 100 W.

    paper (Eq. 10): −100·60 J, then CP − (a·100 + b) = 242 − 230.22 = 11.78 J/s for 300 s.
    skiba-differential: the 6 kJ deficit decays as e^(−(CP − P)·t/W') = e^(−142·300/7841).
    integral models: the expenditure S = 100·tau·(1 − e^(−60/tau)) decays by e^(−300/tau),
    with D_CP = 242 − 100 = 142 W, tau = 546·e^(−1.42) + 316 (Skiba) or 2287.2·142^(−0.688)
    (Bartram).
    """
    if model == "paper":
        return AWC_J - 6000.0 + (CP_W - (A * 100.0 + B_W)) * 300.0
    if model == "skiba-differential":
        return AWC_J - 6000.0 * math.exp(-(CP_W - 100.0) * 300.0 / AWC_J)
    tau_s = 546.0 * math.exp(-1.42) + 316.0 if model == "skiba-integral" else 2287.2 * 142**-0.688
    return AWC_J - 100.0 * tau_s * -math.expm1(-60.0 / tau_s) * math.exp(-300.0 / tau_s)


def test_every_model_name_selects_its_own_equation():
    """Each offered name gives its model's closed form on one ride, and the four answers lie
    more than 50 J apart (each matched to 1e-6 J), so no name can stand for another model
    unnoticed."""
    power_w = np.concatenate((np.full(60, CP_W + 100.0), np.full(300, 100.0)))
    ends_j = {}
    for model in WBAL_MODELS:
        ends_j[model] = _balance(power_w, model).w_j[-1]
        assert ends_j[model] == pytest.approx(_spend_then_rest_j(model), abs=1e-6), model
    assert set(ends_j) == {"paper", "skiba-integral", "skiba-differential", "bartram"}
    values = sorted(ends_j.values())
    assert min(np.diff(values)) > 50.0


@pytest.mark.parametrize("model", ["paper", "skiba-differential", "bartram"])
def test_constant_power_above_cp_spends_linearly(model):
    """Above CP every model spends P − CP joules per second: w = AWC − (P − CP)·t.

    For bartram this holds because a ride with no sample below CP has D_CP = 0 and an infinite
    tau (no decay of the expenditure).
    """
    power_w = CP_W + 60.0
    result = _balance(np.full(100, power_w), model)
    expected = AWC_J - (power_w - CP_W) * np.arange(101)
    np.testing.assert_allclose(result.w_j, expected, rtol=0, atol=1e-9)
    assert result.min_w_j == pytest.approx(AWC_J - 6000.0)
    assert result.min_time_s == 100.0


def test_skiba_integral_above_cp_decays_expenditure_while_working():
    """Skiba (2012)'s convolution recovers even above CP: with D_CP = 0, tau = 546 + 316 s and
    w = AWC − (P − CP)·tau·(1 − e^(−t/tau)), which lies above the straight line by about
    (P − CP)·t²/(2·tau) (here 60·100²/1724 ≈ 340 J at 100 s)."""
    result = _balance(np.full(100, CP_W + 60.0), "skiba-integral")
    tau_s = 862.0
    assert result.tau_s == pytest.approx(tau_s)
    t = np.arange(101)
    expected = AWC_J - 60.0 * tau_s * -np.expm1(-t / tau_s)
    np.testing.assert_allclose(result.w_j, expected, rtol=0, atol=1e-9)
    assert result.w_j[-1] - (AWC_J - 6000.0) == pytest.approx(340.0, abs=15.0)


@pytest.mark.parametrize("model", WBAL_MODELS)
def test_constant_power_below_cp_from_full_stays_full(model):
    """Below CP from a full tank nothing is spent and the cap (or the exponential's fixed point
    at W') holds w at AWC. 150 W is where the paper model still recovers (CP > a·P + b)."""
    result = _balance(np.full(600, 150.0), model)
    np.testing.assert_allclose(result.w_j, AWC_J, rtol=0, atol=1e-9)


@pytest.mark.parametrize("model", ["paper", "skiba-differential", "bartram"])
def test_riding_exactly_at_cp_neither_spends_nor_recovers(model):
    """At u = CP Eq. (10) gives dw/dt = −(u − CP) = 0 (the paper model's recovery branch would
    give CP − (a·CP + b) = 0.82 W instead); the differential model's deficit decays at rate
    (CP − u)/W' = 0, and with no sample below CP Bartram's tau is infinite. So after 6 kJ spent
    the balance stays at AWC − 6000 J through 300 s at exactly CP."""
    result = _balance(np.concatenate((np.full(60, CP_W + 100.0), np.full(300, CP_W))), model)
    np.testing.assert_allclose(result.w_j[60:], AWC_J - 6000.0, rtol=0, atol=1e-9)


def _deplete_then_recover(spend_s=60, spend_w=CP_W + 100.0, rest_s=1200, rest_w=100.0):
    return np.concatenate((np.full(spend_s, spend_w), np.full(rest_s, rest_w)))


def test_paper_recovers_linearly_until_capped():
    """Eq. (10): after spending 6000 J, w rises at CP − a·P − b = 12.78 J/s at 100 W until AWC."""
    result = _balance(_deplete_then_recover(), "paper")
    rate_w = CP_W - (A * 100.0 + B_W)
    s = np.arange(1201)
    expected = np.minimum(AWC_J - 6000.0 + rate_w * s, AWC_J)
    np.testing.assert_allclose(result.w_j[60:], expected, rtol=0, atol=1e-9)
    assert result.w_j[-1] == AWC_J  # 1200 s·12.78 J/s > 6000 J: capped


def test_differential_recovers_exponentially():
    """Skiba (2015): W'bal(s) = W' − (W' − W0)·e^(−(CP − P)·s/W') after the effort."""
    result = _balance(_deplete_then_recover(), "skiba-differential")
    s = np.arange(1201)
    expected = AWC_J - 6000.0 * np.exp(-(CP_W - 100.0) * s / AWC_J)
    np.testing.assert_allclose(result.w_j[60:], expected, rtol=1e-12)


@pytest.mark.parametrize(
    ("model", "tau_formula"), [("skiba-integral", skiba_tau_s), ("bartram", bartram_tau_s)]
)
def test_integral_recovery_closed_form(model, tau_formula):
    """Convolution of a 60 s block of E = 100 W above CP, then rest at 100 W:
    the spent energy is E·tau·(1 − e^(−60/tau)) at the end of the block and decays as
    e^(−s/tau) after it, with D_CP = CP − 100 W (the rest is the only part below CP)."""
    result = _balance(_deplete_then_recover(), model)
    tau_s = tau_formula(CP_W - 100.0)
    assert result.tau_s == pytest.approx(tau_s)
    s = np.arange(1201)
    spent_j = 100.0 * tau_s * -math.expm1(-60.0 / tau_s) * np.exp(-s / tau_s)
    np.testing.assert_allclose(result.w_j[60:], AWC_J - spent_j, rtol=1e-12)


def test_published_time_constants():
    """Skiba (2012): tau = 546·e^(−0.01·D_CP) + 316; Bartram (2018): 2287.2·D_CP^(−0.688)."""
    assert skiba_tau_s(100.0) == pytest.approx(546 * math.exp(-1) + 316)  # 516.9 s
    assert bartram_tau_s(100.0) == pytest.approx(2287.2 * 100**-0.688)  # 96.0 s
    assert bartram_tau_s(0.0) == math.inf


def _random_power(seed=7, n=1500):
    return np.random.default_rng(seed).uniform(0.0, 2.0 * CP_W, n)


def _intermittent_power():
    """10 × (15 s at 1.3·CP, 105 s at 80 W), a 60 s pause at 0 W, then 5 min at CP + 20 W.

    Each 80 W block refills more than the 15 s spent (paper: 105·13.3 J > 15·72.6 J), so the
    cap at AWC is reached inside a second and held, as well as the recovery between efforts.
    """
    block = np.concatenate((np.full(15, 1.3 * CP_W), np.full(105, 80.0)))
    return np.concatenate((np.tile(block, 10), np.zeros(60), np.full(300, CP_W + 20.0)))


def _integral_reference(power_w, tau_s):
    """Direct O(n²) sum: W' − Σ_k E_k·∫_k^(k+1) e^(−(t−u)/tau) du for every whole second t."""
    expended = np.maximum(power_w - CP_W, 0.0)
    w = [AWC_J]
    for t in range(1, power_w.size + 1):
        k = np.arange(t)
        weights = tau_s * (np.exp(-(t - k - 1) / tau_s) - np.exp(-(t - k) / tau_s))
        w.append(AWC_J - float(np.sum(expended[:t] * weights)))
    return np.array(w)


def _fine_step_reference(power_w, model, steps_per_s):
    """Explicit Euler at 1/steps_per_s s with the model's rate equation, capped for the paper."""
    dt = 1.0 / steps_per_s
    w = AWC_J
    out = [w]
    for p in power_w.tolist():
        for _ in range(steps_per_s):
            if p >= CP_W:
                w -= (p - CP_W) * dt
            elif model == "paper":
                w = min(w + (CP_W - (A * p + B_W)) * dt, AWC_J)
            else:
                w += (AWC_J - w) * (CP_W - p) / AWC_J * dt
        out.append(w)
    return np.array(out)


@pytest.mark.parametrize("power_source", [_random_power, _intermittent_power])
@pytest.mark.parametrize("model", ["skiba-integral", "bartram"])
def test_integral_models_match_direct_sum(model, power_source):
    """The O(n) recursion equals the O(n²) convolution sum up to float rounding (1e-8 J on
    sums of at most a few 10⁵ J)."""
    power_w = power_source()
    result = _balance(power_w, model)
    np.testing.assert_allclose(result.w_j, _integral_reference(power_w, result.tau_s), atol=1e-8)


@pytest.mark.parametrize("power_source", [_random_power, _intermittent_power])
def test_paper_matches_fine_step_loop(power_source):
    """The paper's rates are constant within a second, so 10 Euler steps per second are exact
    up to float rounding, the cap included (a capped second stays capped)."""
    power_w = power_source()
    result = _balance(power_w, "paper")
    np.testing.assert_allclose(result.w_j, _fine_step_reference(power_w, "paper", 10), atol=1e-7)


@pytest.mark.parametrize("power_source", [_random_power, _intermittent_power])
def test_differential_matches_fine_step_loop(power_source):
    """Euler with N = 200 steps per second shrinks the deficit by (1 − x/N)^N instead of e^(−x),
    x = (CP − P)/W' ≤ CP/W' = 0.031: a relative error below x²/(2N) = 2.4e-6 of the deficit
    per second. The errors of earlier seconds shrink with the deficit, so their sum over the
    ride, n·2.4e-6·AWC, bounds the difference."""
    power_w = power_source()
    steps = 200
    result = _balance(power_w, "skiba-differential")
    reference = _fine_step_reference(power_w, "skiba-differential", steps)
    bound_j = power_w.size * (CP_W / AWC_J) ** 2 / (2 * steps) * AWC_J
    assert np.max(np.abs(result.w_j - reference)) <= bound_j


def test_balance_is_not_clipped_at_zero():
    """156 s at CP + 100 W spends 15600 J from 7841 J: w ends at −7759 J, not 0. The balance
    AWC − 100·t is negative from t = 79 s (AWC/100 = 78.4 s) on: 156 − 78 = 78 seconds."""
    result = _balance(np.full(156, CP_W + 100.0), "paper")
    assert result.min_w_j == pytest.approx(AWC_J - 15600.0)
    assert result.min_time_s == 156.0
    assert result.time_below_zero_s == 78.0


def test_to_dict_is_json_with_arrays_as_lists():
    result = _balance(_intermittent_power(), "skiba-integral")
    document = json.loads(json.dumps(result.to_dict()))
    assert document["model"] == "skiba-integral"
    assert len(document["time_s"]) == len(document["w_j"]) == _intermittent_power().size + 1
    assert document["min_w_j"] == min(document["w_j"])
    assert document["w_j"][round(document["min_time_s"])] == document["min_w_j"]
    assert document["tau_s"] == result.tau_s


def test_paper_model_without_recovery_parameters_is_refused():
    with pytest.raises(InputError, match="pacinglab fit recovery"):
        w_prime_balance(np.full(10, 100.0), cp_w=CP_W, awc_j=AWC_J, model="paper")


def test_unknown_model_and_bad_power_are_refused():
    with pytest.raises(InputError, match="choose one of paper, skiba-integral"):
        _balance(np.full(10, 100.0), "monod")
    with pytest.raises(InputError, match="second 3"):
        _balance([100.0, 100.0, 100.0, math.nan], "paper")
    with pytest.raises(InputError, match="non-empty"):
        _balance([], "paper")


@pytest.mark.parametrize(("seconds", "warned"), [(43, False), (45, True)])
def test_a_balance_below_minus_10_percent_of_awc_warns(seconds, warned):
    # 200 W above CP spends 200 J a second (Eq. 3): 43 s leave 7841 − 8600 = −759 J (−9.7 %
    # of AWC), 45 s leave −1159 J (−14.8 %), beyond the −10 % a fitted AWC and meter noise
    # explain. Below 0 from second 40 on, and at 0 W the tank refills at CP − b = 19.5 J/s, so
    # the 60 s of rest stay below 0 too: 6 + 59 s.
    power = [CP_W + 200.0] * seconds + [0.0] * 60
    result = _balance(power, "paper")
    assert result.min_w_j == pytest.approx(AWC_J - 200.0 * seconds)
    if not warned:
        assert result.warnings == () and result.to_dict()["warnings"] == []
        return
    (warning,) = result.warnings
    assert warning == (
        "W' balance (paper model) falls to -1159 J (-15 % of AWC) at 0:00:45 and is below 0 for "
        "65 s in all: the ride was harder than the profile (CP 242 W, AWC 7841 J) allows, so the "
        "profile underrates the rider; refit CP and AWC with a 3MT and a and b with interval tests"
    )
    assert result.to_dict()["warnings"] == [warning]


def test_paper_model_needs_both_recovery_parameters():
    with pytest.raises(InputError, match="pacinglab fit recovery"):
        w_prime_balance(np.full(10, 100.0), cp_w=CP_W, awc_j=AWC_J, model="paper", recovery_a=A)


@pytest.mark.parametrize(
    ("cp_w", "awc_j", "message"),
    [
        (0.0, AWC_J, "CP must be a positive number of watts, got 0.0"),
        (math.inf, AWC_J, "CP must be a positive number of watts, got inf"),
        (CP_W, 0.0, "AWC must be a positive number of joules, got 0.0"),
        (CP_W, math.nan, "AWC must be a positive number of joules, got nan"),
    ],
)
def test_a_balance_needs_a_positive_finite_cp_and_awc(cp_w, awc_j, message):
    with pytest.raises(InputError, match=message):
        w_prime_balance(np.full(10, 100.0), cp_w=cp_w, awc_j=awc_j, model="skiba-differential")


def test_the_result_carries_its_athlete_and_counts_seconds_below_zero():
    """6000 J tank, 60 W above CP: 100 s end exactly at 0 J (not below), 102 s end 120 J below
    after 2 seconds under 0 J. The integral models' tau is reported, the others' is None."""
    ride = functools.partial(w_prime_balance, cp_w=CP_W, awc_j=6000.0, model="skiba-differential")
    exact = ride(np.full(100, CP_W + 60.0))
    assert (exact.cp_w, exact.awc_j, exact.w_j[-1]) == (CP_W, 6000.0, 0.0)
    assert exact.time_below_zero_s == 0.0
    over = ride(np.full(102, CP_W + 60.0))
    assert (over.time_below_zero_s, over.min_w_j) == (2.0, -120.0)
    assert _balance(np.full(10, 100.0), "paper").tau_s is None
    assert ride(np.full(10, 100.0)).tau_s is None


def test_the_shortfall_counts_only_samples_below_cp():
    # D_CP averages the samples under CP: 142 W, not the 242 W one at CP, so D_CP = 100 W.
    assert mean_shortfall_below_cp_w(np.array([CP_W, CP_W - 100.0]), CP_W) == 100.0


def test_bartram_tau_is_finite_for_any_shortfall():
    # 2287.2·D_CP^(−0.688): 3686 s at D_CP = 0.5 W; only D_CP = 0 (nothing below CP) is ∞.
    assert bartram_tau_s(0.5) == pytest.approx(2287.2 * 0.5**-0.688)
    assert bartram_tau_s(0.0) == math.inf
