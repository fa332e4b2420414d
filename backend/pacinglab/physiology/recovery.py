"""Recovery of AWC below CP, calibrated from interval tests (the paper's Section IV, Fig. 4).

The interval test: a warm-up below CP, 2 min at CP4 = CP + AWC/240 (which spends half of AWC),
a recovery at a set power P_rec for T_rec, then a 3-minute all-out test that empties what is
left, then a cool-down. The energy recovered is found, as in the paper, "by subtracting AWC from
the summation of areas above CP through the entire test":

    w_rec = D + E_allout + w_end − AWC

with D = ∫(P − CP) dt over the CP4 interval (the deficit), E_allout = ∫(P − CP) dt over the
all-out and w_end the energy still left when the all-out stops. Eq. (2) turns it into the
adjusted recovery power P_adj = CP − w_rec / T_rec, and Eq. (4), P_adj = a·P + b, is fitted by
least squares to P_adj averaged per recovery power.

A recovery that refills the whole tank (CP − (a·P_rec + b) > 0 for all of T_rec, with w capped
at AWC) only says w_rec ≥ D; such saturated tests are detected and left out of the fit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from pacinglab.errors import InputError
from pacinglab.ranges import RANGES

MIN_HARD_PHASE_S = 30
"""A phase above CP counts as the CP4 interval or the all-out only if it lasts this long."""

MAX_DIP_IN_HARD_PHASE_S = 10
"""Dips below CP shorter than this do not end a hard phase (noise around CP, gear changes)."""

MIN_RECOVERY_S = 30
"""Shortest recovery the analysis accepts: shorter ones are dominated by the phase edges."""

NEAR_CP_W = 10.0
"""A dip below CP shorter than `MIN_RECOVERY_S` whose mean stays within this many watts of CP
does not end a hard phase either: it is noise around CP (an all-out that has emptied the tank
wavers around CP by a few watts each second, and the seconds of a dip are those that fell
below, about 0.8 of that scatter below CP on average), not a recovery."""

EFFORT_WINDOW_S = 120
"""The CP4 interval's 2 min: the window in which a record must show an effort to fall back from."""

FALL_BACK_FRACTION = 0.10
"""An interval test falls back after an effort: some 30 s (`MIN_RECOVERY_S`) lie at least 10 %
below an earlier 2 min (the recovery or the cool-down; the protocol's recoveries lie 15-70 %
below CP4 and its cool-down more). A ramp test's noise reaches 3-4 %."""

MAX_DRAIN_FRACTION_OF_CP = 0.05
"""A recovery below CP may drain the tank (Eq. (3) where a·P + b > CP) at up to 5 % of CP on
average. Table II's largest drain below CP is Sub 12's a·CP + b − CP = 5 W, 2.3 % of CP."""

TAIL_FOR_RESIDUAL_S = 60
"""Seconds at the end of the all-out used to estimate the energy left (Eq. (5) decay)."""

SATURATION_SIGMAS = 3.0
"""How many standard deviations of the w_rec noise a test may sit below D and still be saturated."""

SATURATION_FLOOR_FRACTION_OF_AWC = 0.01
"""Smallest saturation margin, as a fraction of AWC: covers the residual estimate and rounding."""

SAME_RECOVERY_POWER_W = 5.0
"""Tests whose recovery powers lie within this many watts are averaged as one power (Fig. 6)."""

CP4_INTERVAL_S = (90, 150)
"""The CP4 interval lasts 2 min (Fig. 4); its edges are found to a few seconds, so 90–150 s."""

ALL_OUT_S = (60, 240)
"""The final all-out is a 3MT: 180 s, of which the seconds above CP count (a small tank reaches
CP after about 115 s, Table II's Sub 9); 60–240 s."""

MIN_ALL_OUT_FADE_W = 5.0
MIN_ALL_OUT_FADE_FRACTION = 0.02
"""The all-out fades: its first 30 s at least max(5 W, 2 % of the last 30 s) above its last."""


@dataclass(frozen=True)
class IntervalTestAnalysis:
    """One interval test taken apart into its phases and the energy recovered.

    Times are elapsed seconds; a phase `[start_s, end_s)` covers the seconds from `start_s` up to
    but not including `end_s`. Energies are in J, powers in W.
    """

    label: str
    cp_w: float
    awc_j: float
    alpha_per_s: float | None
    cp4_start_s: float
    cp4_end_s: float
    cp4_power_w: float
    recovery_start_s: float
    recovery_end_s: float
    recovery_s: float
    recovery_power_w: float
    all_out_start_s: float
    all_out_end_s: float
    deficit_j: float
    all_out_work_above_cp_j: float
    residual_j: float
    recovered_j: float
    adjusted_power_w: float
    saturation_margin_j: float
    saturated: bool
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        """JSON-ready form (tuples as lists)."""
        out = asdict(self)
        out["warnings"] = list(self.warnings)
        return out


@dataclass(frozen=True)
class RecoveryPoint:
    """Mean adjusted power (Eq. (2)) of the unsaturated tests at one recovery power."""

    recovery_power_w: float
    adjusted_power_w: float
    n_tests: int
    recovery_durations_s: tuple[float, ...]
    labels: tuple[str, ...]

    def to_dict(self) -> dict:
        """JSON-ready form (tuples as lists)."""
        out = asdict(self)
        out["recovery_durations_s"] = list(self.recovery_durations_s)
        out["labels"] = list(self.labels)
        return out


@dataclass(frozen=True)
class RecoveryFit:
    """Eq. (4), P_adj = a·P + b, fitted to interval tests.

    `recovery_a` and `recovery_b_w` are None when fewer than two recovery powers are left after
    dropping saturated tests, or when the line is no recovery model (a outside 0 to 1, b not
    below CP); `reason` then says what to add or check. `r_squared` needs three or more
    points (two points always lie on a line) and `rms_residual_w` is the root-mean-square
    distance of the points from the line.

    `recovery_a_se` (dimensionless) and `recovery_b_se_w` (W) are the standard errors of
    ordinary least squares through the n points (P_i, P_adj,i), each point weighted alike as
    in the fit: with the design matrix J = [P_i, 1] and the residual variance
    s² = SSR/(n − 2),

        cov(a, b) = s²·(JᵀJ)⁻¹,   se(a) = s/√Sxx,   se(b) = s·√(1/n + P̄²/Sxx),

    Sxx = Σ(P_i − P̄)². They need three or more points (two leave no residual to estimate s
    from) and are None with a and b. With the paper's three points s rests on one degree of
    freedom, so each standard error is rough (s/σ is then |N(0, 1)|, spread 75 % of its mean).
    The points count as equally precise, as in the fit. In the paper's nine tests they are
    not: the 80 W point rests on the 2 min test alone (the longer ones refill the tank), 3-4
    times noisier than a mean of three, and far from the others; with 3-5 W of meter noise the
    root-mean-square se(a) is 0.003 where a scatters by 0.004-0.0055 over seeds
    (benchmarks/calibration_accuracy.py), so read se(a) as a lower bound there. The keys are
    those of the athlete profile (`pacinglab.athlete_profile.STANDARD_ERRORS`), where applying the
    fit stores them beside a and b.
    """

    recovery_a: float | None
    recovery_b_w: float | None
    points: tuple[RecoveryPoint, ...]
    r_squared: float | None
    rms_residual_w: float | None
    tests: tuple[IntervalTestAnalysis, ...]
    warnings: tuple[str, ...]
    reason: str | None = None
    recovery_a_se: float | None = None
    recovery_b_se_w: float | None = None

    def to_dict(self) -> dict:
        """JSON-ready form with the per-test details under `tests`."""
        return {
            "recovery_a": self.recovery_a,
            "recovery_b_w": self.recovery_b_w,
            "points": [p.to_dict() for p in self.points],
            "r_squared": self.r_squared,
            "rms_residual_w": self.rms_residual_w,
            "tests": [t.to_dict() for t in self.tests],
            "warnings": list(self.warnings),
            "reason": self.reason,
            "recovery_a_se": self.recovery_a_se,
            "recovery_b_se_w": self.recovery_b_se_w,
        }


def analyse_interval_test(
    time_s: np.ndarray,
    power_w: np.ndarray,
    *,
    cp_w: float,
    awc_j: float,
    alpha_per_s: float | None = None,
    label: str = "",
) -> IntervalTestAnalysis:
    """Find the phases of one interval test (Fig. 4) and the energy recovered in it.

    Phases come from the power alone. A hard phase is a run of seconds above CP in which dips
    below CP last under `MAX_DIP_IN_HARD_PHASE_S`, or under `MIN_RECOVERY_S` while their mean
    stays within `NEAR_CP_W` of CP (noise around CP); the first hard phase of at least
    `MIN_HARD_PHASE_S` is the CP4 interval, the next one the all-out (it starts at the sharp
    rise after the recovery and ends at its last second above CP), and the recovery is what
    lies between. Summing only inside the two hard phases keeps the noise of the warm-up,
    recovery and cool-down out of w_rec.

    - T_rec: seconds of recovery; P_rec: their mean power.
    - D = Σ (P − CP) over the CP4 interval (signed); E_allout = Σ (P − CP) over the all-out.
    - w_end (residual): at maximal effort Eq. (5) gives P − CP = alpha·w, so w decays as
      e^(−alpha·t) and the excess over the last N seconds is S_N = w_end·(e^(alpha·N) − 1);
      hence w_end = S_N / (e^(alpha·N) − 1), exact for 1 s means of the exponential and far
      less noisy than one second's excess / alpha. Without alpha, w_end = 0 and w_rec is a
      lower bound (a warning says so).
    - w_rec = D + E_allout + w_end − AWC; P_adj = CP − w_rec / T_rec (Eq. (2)).

    Saturation: a full refill makes E_allout + w_end = AWC, so w_rec = D up to noise. The test
    is marked saturated when w_rec ≥ D − margin with margin = max(3·sigma_w, 1 % of AWC):
    sigma_w = sigma_1s·√(n_hard) is the standard deviation of a sum of n_hard independent
    seconds with the second-to-second scatter sigma_1s measured in the steady CP4 interval
    (std of first differences / √2); the 1 % floor covers the residual estimate and meter
    rounding when the record is almost noiseless. An unsaturated test inside the margin is
    dropped too, which costs data but never biases the fit.

    Raises InputError, without naming the file (the caller does), when the record is not a
    1 Hz series or does not follow the protocol: a record that rises and never falls back
    (a ramp test, whatever the CP), then exactly two hard phases, a CP4 interval of
    `CP4_INTERVAL_S` spending more than 0 and at most AWC, a recovery below CP, an all-out of
    `ALL_OUT_S` that fades; and when w_rec exceeds D + margin (the tank never refills beyond
    AWC) or falls below −(drain + margin), with drain = `MAX_DRAIN_FRACTION_OF_CP`·CP·T_rec: a
    recovery below CP may drain the tank where a·P + b > CP (Eq. (3), Table II's Sub 12 above
    174 W), but only slowly.
    """
    time, power = _validated_series(time_s, power_w)
    if not (math.isfinite(cp_w) and cp_w > 0):
        raise InputError(f"CP must be a positive number of watts, got {cp_w}")
    if not (math.isfinite(awc_j) and awc_j > 0):
        raise InputError(f"AWC must be a positive number of joules, got {awc_j}")
    if alpha_per_s is not None and not (math.isfinite(alpha_per_s) and alpha_per_s > 0):
        raise InputError(f"alpha must be a positive rate in 1/s, got {alpha_per_s}")
    name = f"{label}: " if label else ""
    cp4_start, cp4_end, all_out_start, all_out_end = _protocol_phases(time, power, cp_w, awc_j)
    recovery_s = all_out_start - cp4_end
    recovery_power_w = float(power[cp4_end:all_out_start].mean())

    warnings: list[str] = []
    excess = power - cp_w
    deficit_j = float(excess[cp4_start:cp4_end].sum())
    all_out_j = float(excess[all_out_start:all_out_end].sum())
    if not 0.0 < deficit_j <= awc_j:
        raise InputError(
            f"the CP4 interval ({cp4_end - cp4_start} s at {power[cp4_start:cp4_end].mean():.0f} "
            f"W) spent {deficit_j:.0f} J above CP, outside 0 to AWC ({awc_j:.0f} J): the "
            f"protocol's 2 min at CP4 = {cp_w + awc_j / 240:.0f} W spend half of AWC; check CP "
            "and AWC, or that the file is an interval test"
        )
    if abs(deficit_j - awc_j / 2) > 0.25 * awc_j:
        warnings.append(
            f"{name}the CP4 interval spent {deficit_j:.0f} J above CP, far from the AWC/2 = "
            f"{awc_j / 2:.0f} J the protocol plans; check CP and AWC"
        )

    if alpha_per_s is None:
        residual_j = 0.0
        warnings.append(
            f"{name}no alpha given, so the all-out is taken to end with an empty tank: "
            "w_rec is a lower bound; pass alpha from the 3-minute test to estimate what is left"
        )
    else:
        tail_s = min(TAIL_FOR_RESIDUAL_S, all_out_end - all_out_start - 5)
        tail_j = float(excess[all_out_end - tail_s : all_out_end].sum())
        residual_j = max(tail_j, 0.0) / math.expm1(alpha_per_s * tail_s)
        if residual_j > 0.1 * awc_j:
            warnings.append(
                f"{name}the all-out ends with about {residual_j:.0f} J of {awc_j:.0f} J left: "
                "w_rec leans on the alpha estimate; a longer all-out empties the tank"
            )

    recovered_j = deficit_j + all_out_j + residual_j - awc_j
    adjusted_power_w = cp_w - recovered_j / recovery_s

    cp4 = power[cp4_start:cp4_end]
    scatter_w = float(np.std(np.diff(cp4)) / math.sqrt(2.0)) if cp4.size > 2 else 0.0
    n_hard = (cp4_end - cp4_start) + (all_out_end - all_out_start)
    margin_j = max(
        SATURATION_SIGMAS * scatter_w * math.sqrt(n_hard),
        SATURATION_FLOOR_FRACTION_OF_AWC * awc_j,
    )
    if recovered_j > deficit_j + margin_j:
        raise InputError(
            f"the recovery ({recovery_s} s at {recovery_power_w:.0f} W) would have recovered "
            f"w_rec = {recovered_j:.0f} J, {recovered_j - deficit_j:.0f} J more than the "
            f"{deficit_j:.0f} J the CP4 interval spent: the tank never refills beyond AWC, so "
            "the test spent more above CP than the AWC given allows; check CP and AWC (from the "
            "3MT), or that the file is an interval test"
        )
    max_drain_w = MAX_DRAIN_FRACTION_OF_CP * cp_w
    if recovered_j < -(max_drain_w * recovery_s + margin_j):
        raise InputError(
            f"the tank lost {-recovered_j:.0f} J during a recovery ridden below CP "
            f"({recovery_s} s at {recovery_power_w:.0f} W), {-recovered_j / recovery_s:.1f} W "
            f"on average: more than a recovery below CP can drain (Eq. (3); at most "
            f"{100 * MAX_DRAIN_FRACTION_OF_CP:.0f} % of CP, {max_drain_w:.1f} W) and the "
            f"{margin_j:.0f} J noise margin, so the all-out did not empty what was left; check CP "
            "and AWC, or that the all-out was ridden all-out"
        )
    saturated = recovered_j >= deficit_j - margin_j
    if saturated:
        warnings.append(
            f"{name}the recovery ({recovery_s} s at {recovery_power_w:.0f} W) refilled the tank: "
            f"w_rec = {recovered_j:.0f} J matches the {deficit_j:.0f} J spent within the "
            f"{margin_j:.0f} J noise margin, so it is only a lower bound and the test is left out "
            "of the fit"
        )

    return IntervalTestAnalysis(
        label=label,
        cp_w=float(cp_w),
        awc_j=float(awc_j),
        alpha_per_s=None if alpha_per_s is None else float(alpha_per_s),
        cp4_start_s=float(time[cp4_start]),
        cp4_end_s=float(time[cp4_end - 1] + 1),
        cp4_power_w=float(cp4.mean()),
        recovery_start_s=float(time[cp4_end]),
        recovery_end_s=float(time[all_out_start]),
        recovery_s=float(recovery_s),
        recovery_power_w=recovery_power_w,
        all_out_start_s=float(time[all_out_start]),
        all_out_end_s=float(time[all_out_end - 1] + 1),
        deficit_j=deficit_j,
        all_out_work_above_cp_j=all_out_j,
        residual_j=residual_j,
        recovered_j=recovered_j,
        adjusted_power_w=adjusted_power_w,
        saturation_margin_j=margin_j,
        saturated=saturated,
        warnings=tuple(warnings),
    )


def fit_recovery_model(analyses: Sequence[IntervalTestAnalysis]) -> RecoveryFit:
    """Fit Eq. (4), P_adj = a·P + b, to the unsaturated interval tests.

    As in the paper (Fig. 6), P_adj is first averaged over the tests at each recovery power
    (powers within `SAME_RECOVERY_POWER_W` are one power), then a and b are the least-squares
    line through those points. Saturated tests only bound P_adj from above and are left out.
    With fewer than two recovery powers left, or a line that is no recovery model (a outside 0
    to 1, b not below CP), a and b are None and `reason` says what to add or check.
    """
    if not analyses:
        raise InputError("no interval tests given: analyse at least two tests first")
    cps = sorted({round(t.cp_w, 1) for t in analyses})
    awcs = sorted({round(t.awc_j) for t in analyses})
    if len(cps) > 1 or len(awcs) > 1:
        raise InputError(
            f"the tests were analysed with different CP ({cps} W) or AWC ({awcs} J): "
            "analyse every test of one rider with the same CP and AWC"
        )
    cp_w = analyses[0].cp_w
    warnings = [w for t in analyses for w in t.warnings]
    used = sorted((t for t in analyses if not t.saturated), key=lambda t: t.recovery_power_w)
    n_saturated = len(analyses) - len(used)

    groups: list[list[IntervalTestAnalysis]] = []
    for test in used:
        if groups and test.recovery_power_w - groups[-1][0].recovery_power_w <= (
            SAME_RECOVERY_POWER_W
        ):
            groups[-1].append(test)
        else:
            groups.append([test])
    points = tuple(
        RecoveryPoint(
            recovery_power_w=float(np.mean([t.recovery_power_w for t in g])),
            adjusted_power_w=float(np.mean([t.adjusted_power_w for t in g])),
            n_tests=len(g),
            recovery_durations_s=tuple(t.recovery_s for t in g),
            labels=tuple(t.label for t in g),
        )
        for g in groups
    )

    if len(points) < 2:
        dropped = f" after dropping {n_saturated} saturated tests" if n_saturated else ""
        if points:
            left = f"only one recovery power ({points[0].recovery_power_w:.0f} W) left{dropped}"
        else:
            left = f"no unsaturated test left{dropped}"
        reason = (
            f"{left}; a and b need tests at two or more recovery powers: add a shorter or "
            "harder recovery"
        )
        return _refused_fit(points, analyses, warnings, reason)

    p_w = np.array([p.recovery_power_w for p in points])
    p_adj_w = np.array([p.adjusted_power_w for p in points])
    a, b_w = np.polyfit(p_w, p_adj_w, 1)
    residual_w = p_adj_w - (a * p_w + b_w)
    rms_residual_w = float(np.sqrt(np.mean(residual_w**2)))
    r_squared = None
    if len(points) >= 3:
        spread = float(np.sum((p_adj_w - p_adj_w.mean()) ** 2))
        r_squared = 1.0 - float(np.sum(residual_w**2)) / spread if spread > 0 else None
    refusal = implausible_line(float(a), float(b_w), cp_w)
    if refusal is not None:
        return _refused_fit(points, analyses, warnings, refusal, r_squared, rms_residual_w)
    recovery_a_se = recovery_b_se_w = None
    if len(points) >= 3:
        design = np.column_stack((p_w, np.ones_like(p_w)))
        variance_w2 = float(np.sum(residual_w**2)) / (len(points) - 2)
        covariance = variance_w2 * np.linalg.inv(design.T @ design)
        recovery_a_se, recovery_b_se_w = (float(math.sqrt(v)) for v in np.diag(covariance))
    if a * cp_w + b_w > cp_w:
        zero_recovery_w = (cp_w - b_w) / a
        warnings.append(
            f"the fitted model recovers nothing above {zero_recovery_w:.0f} W "
            f"(a·P + b ≥ CP there), so riding between {zero_recovery_w:.0f} W and CP "
            f"({cp_w:.0f} W) still drains AWC"
        )
    return RecoveryFit(
        recovery_a=float(a),
        recovery_b_w=float(b_w),
        points=points,
        r_squared=r_squared,
        rms_residual_w=rms_residual_w,
        tests=tuple(analyses),
        warnings=tuple(warnings),
        recovery_a_se=recovery_a_se,
        recovery_b_se_w=recovery_b_se_w,
    )


def _refused_fit(
    points: tuple[RecoveryPoint, ...],
    analyses: Sequence[IntervalTestAnalysis],
    warnings: Sequence[str],
    reason: str,
    r_squared: float | None = None,
    rms_residual_w: float | None = None,
) -> RecoveryFit:
    """No a and b: the fit's points and tests as they are, with the `reason` to act on."""
    return RecoveryFit(
        recovery_a=None,
        recovery_b_w=None,
        points=points,
        r_squared=r_squared,
        rms_residual_w=rms_residual_w,
        tests=tuple(analyses),
        warnings=tuple(warnings),
        reason=reason,
    )


def implausible_line(a: float, b_w: float, cp_w: float) -> str | None:
    """Why P_adj = a·P + b cannot be an athlete's recovery model, or None when it can.

    Eq. (4) needs 0 ≤ a < 1 (recovery slows as power rises towards CP, and P_adj rises with
    P), b inside the athlete range, and b < CP (the athlete recovers at 0 W).
    """
    points = "the tests' adjusted powers do not lie on a recovery line"
    if not 0.0 <= a < 1.0:
        return (
            f"the fitted a = {a:.3f} lies outside 0 to 1 ({points}: with a below 0 harder "
            "riding would recover faster); check CP and AWC, and that every file is an "
            "interval test"
        )
    low_w, high_w, _ = RANGES["recovery_b_w"]
    if not low_w <= b_w <= high_w or b_w >= cp_w:
        return (
            f"the fitted b = {b_w:.1f} W lies outside {low_w:.0f} W to CP ({cp_w:.0f} W) "
            f"({points}); check CP and AWC, and that every file is an interval test"
        )
    return None


def _protocol_phases(
    time: np.ndarray, power: np.ndarray, cp_w: float, awc_j: float
) -> tuple[int, int, int, int]:
    """Indices (CP4 start, CP4 end, all-out start, all-out end) of the Fig. 4 protocol.

    InputError, saying what the file holds instead, unless it falls back after an effort
    (`_never_falls_back`) and has exactly two hard phases: a CP4 interval of about 2 min, a
    recovery below CP of `MIN_RECOVERY_S` or more, and an all-out of about 3 min whose power
    fades.
    """
    never_falls_back = _never_falls_back(power)
    if never_falls_back is not None:
        raise InputError(never_falls_back)
    hard = _hard_phases(power, cp_w)
    cp4_w = cp_w + awc_j / 240
    if not hard:
        raise InputError(
            f"no effort above CP ({cp_w:.0f} W) lasting {MIN_HARD_PHASE_S} s or more: "
            f"the interval test needs 2 min at CP4 = {cp4_w:.0f} W after the warm-up"
        )
    cp4_start, cp4_end = hard[0]
    if len(hard) == 1:
        if cp4_end - cp4_start > 2 * 120 + MIN_RECOVERY_S:
            raise InputError(
                f"this is not an interval test: power stays above CP ({cp_w:.0f} W) for "
                f"{cp4_end - cp4_start} s without a break, where the protocol (Fig. 4) rides "
                "2 min at CP4 and then recovers below CP before the all-out"
            )
        raise InputError(
            f"no all-out effort above CP ({cp_w:.0f} W) after the CP4 interval that "
            f"ends at {time[cp4_end - 1] + 1:.0f} s: the record must include the 3-minute all-out"
        )
    if len(hard) > 2:
        starts = ", ".join(f"{time[start] / 60:.0f}" for start, _ in hard[:6])
        more = ", …" if len(hard) > 6 else ""
        raise InputError(
            f"this is not an interval test: it holds {len(hard)} efforts above CP "
            f"({cp_w:.0f} W) of {MIN_HARD_PHASE_S} s or more (starting at minutes {starts}{more}), "
            "where the protocol (Fig. 4) has two: 2 min at CP4 and, after a recovery below CP, "
            "a 3-minute all-out"
        )
    low_s, high_s = CP4_INTERVAL_S
    if not low_s <= cp4_end - cp4_start <= high_s:
        raise InputError(
            f"this is not an interval test: its first effort above CP ({cp_w:.0f} W) lasts "
            f"{cp4_end - cp4_start} s, where the protocol's CP4 interval (Fig. 4) holds "
            f"{cp4_w:.0f} W for 2 min ({low_s}–{high_s} s accepted)"
        )
    all_out_start, all_out_end = hard[1]
    recovery_s = all_out_start - cp4_end
    if recovery_s < MIN_RECOVERY_S:
        raise InputError(
            f"the recovery between the CP4 interval and the all-out lasts {recovery_s} s; "
            f"the analysis needs at least {MIN_RECOVERY_S} s below CP"
        )
    recovery_power_w = float(power[cp4_end:all_out_start].mean())
    if recovery_power_w >= cp_w:
        raise InputError(
            f"the recovery averages {recovery_power_w:.0f} W, not below CP ({cp_w:.0f} W): "
            "recovery must be ridden below CP"
        )
    all_out_s = all_out_end - all_out_start
    low_s, high_s = ALL_OUT_S
    if not low_s <= all_out_s <= high_s:
        raise InputError(
            f"this is not an interval test: its last effort above CP ({cp_w:.0f} W) lasts "
            f"{all_out_s} s, where the protocol ends with a 3-minute all-out (Fig. 4; "
            f"{low_s}–{high_s} s above CP accepted)"
        )
    first_w = float(power[all_out_start : all_out_start + 30].mean())
    last_w = float(power[all_out_end - 30 : all_out_end].mean())
    if first_w - last_w < max(MIN_ALL_OUT_FADE_W, MIN_ALL_OUT_FADE_FRACTION * last_w):
        raise InputError(
            f"this is not an interval test: its last effort does not fade as an all-out does "
            f"(first 30 s {first_w:.0f} W, last 30 s {last_w:.0f} W); the protocol (Fig. 4) "
            "ends with a 3-minute all-out that starts with a sprint and fades towards CP"
        )
    return cp4_start, cp4_end, all_out_start, all_out_end


def _validated_series(time_s: np.ndarray, power_w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    time = np.asarray(time_s, dtype=float)
    power = np.asarray(power_w, dtype=float)
    if time.ndim != 1 or power.shape != time.shape:
        raise InputError(
            f"time ({time.size} values) and power ({power.size} values) must be two 1-D "
            "series of the same length"
        )
    if time.size < 2 or np.any(np.abs(np.diff(time) - 1.0) > 1e-6):
        raise InputError(
            "the interval test must be a 1 Hz series (one power value per second): "
            "resample it with power_1hz"
        )
    bad = np.flatnonzero(~np.isfinite(power))
    if bad.size:
        raise InputError(
            f"power at {time[bad[0]]:.0f} s is not a number: resample with power_1hz, "
            "which fills gaps with 0 W"
        )
    return time, power


def _hard_phases(power: np.ndarray, cp_w: float) -> list[tuple[int, int]]:
    """Index ranges [start, end) of the phases above CP that last `MIN_HARD_PHASE_S` or more.

    Each phase starts and ends on a second above CP; dips below CP inside it are kept (and
    counted, signed) when they are shorter than `MAX_DIP_IN_HARD_PHASE_S`, or shorter than
    `MIN_RECOVERY_S` (no recovery the analysis accepts) with a mean within `NEAR_CP_W` of CP:
    an all-out that fades to CP and wavers around it stays one effort.
    """
    above = np.flatnonzero(power > cp_w)
    if above.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(above) > MAX_DIP_IN_HARD_PHASE_S)
    starts = np.concatenate(([above[0]], above[breaks + 1]))
    ends = np.concatenate((above[breaks], [above[-1]])) + 1
    phases = [(int(starts[0]), int(ends[0]))]
    for start, end in zip(starts[1:].tolist(), ends[1:].tolist(), strict=True):
        dip_w = power[phases[-1][1] : start]
        if dip_w.size < MIN_RECOVERY_S and float(dip_w.mean()) >= cp_w - NEAR_CP_W:
            phases[-1] = (phases[-1][0], end)
        else:
            phases.append((start, end))
    return [(s, e) for s, e in phases if e - s >= MIN_HARD_PHASE_S]


def _never_falls_back(power: np.ndarray) -> str | None:
    """Why the record is no interval test whatever the CP, or None when it may be one.

    The protocol rises to an effort and falls back from it (the recovery after the CP4
    interval, the cool-down after the all-out). A ramp or step test ended at exhaustion only
    rises: its hardest `EFFORT_WINDOW_S` lie above its easiest `MIN_RECOVERY_S` before them by
    `FALL_BACK_FRACTION` or more, and no `MIN_RECOVERY_S` of it lie that far below any earlier
    `EFFORT_WINDOW_S`. Rolling means, no CP: the same answer for every CP. A record too short
    for the two windows, or that never rises (flat), is left to the checks that use CP.
    """
    if power.size < EFFORT_WINDOW_S + MIN_RECOVERY_S:
        return None
    cumulative = np.concatenate(([0.0], np.cumsum(power)))
    effort_w = (cumulative[EFFORT_WINDOW_S:] - cumulative[:-EFFORT_WINDOW_S]) / EFFORT_WINDOW_S
    easy_w = (cumulative[MIN_RECOVERY_S:] - cumulative[:-MIN_RECOVERY_S]) / MIN_RECOVERY_S
    hardest = int(np.argmax(effort_w))
    if hardest < MIN_RECOVERY_S:
        return None
    easiest_before_w = float(easy_w[: hardest - MIN_RECOVERY_S + 1].min())
    if effort_w[hardest] < (1.0 + FALL_BACK_FRACTION) * easiest_before_w:
        return None
    # each 30 s window from EFFORT_WINDOW_S on, against the hardest 2 min ending before it
    hardest_before_w = np.maximum.accumulate(effort_w)[: easy_w.size - EFFORT_WINDOW_S]
    if np.any(easy_w[EFFORT_WINDOW_S:] <= (1.0 - FALL_BACK_FRACTION) * hardest_before_w):
        return None
    return (
        f"this is not an interval test: its power rises (from {easiest_before_w:.0f} W over its "
        f"easiest 30 s to {effort_w[hardest]:.0f} W over its hardest 2 min) and never falls "
        f"back: no 30 s of it lie {100 * FALL_BACK_FRACTION:.0f} % or more below an earlier "
        "2 min, so it holds no recovery; an interval test (Fig. 4) rides 2 min at CP4, "
        "recovers below CP for 2–15 min, then rides a 3-minute all-out"
    )
