"""Fitted vs true calibration for the six subjects of the paper's Table II.

Synthetic 3MTs and interval tests are generated from the paper's own model with the known
parameters (tests/support/synthetic.py, tests/support/synthetic_intervals.py), fitted, and
compared. Prints one table per fit: the true value, the mean fitted value and the worst error
over SEEDS seeds; for the paper's nine interval tests (Fig. 4) also the spread of a and b beside
the fit's standard errors.

    .venv/bin/python benchmarks/calibration_accuracy.py [SEEDS]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from pacinglab.errors import InputError
from pacinglab.physiology.recovery import analyse_interval_test, fit_recovery_model
from pacinglab.physiology.three_minute_test import fit_three_minute_test

from support.subjects import TABLE_II
from support.synthetic import ERGOMETER_NOISE_W, TOLERANCE_NOISE_W, synthetic_three_minute_test
from support.synthetic_intervals import (
    FIG4_P_GET_W,
    NOISE_W,
    PROTOCOLS,
    fig4_interval_tests,
    synthetic_interval_test,
)


def three_minute_tests(seeds: int) -> None:
    print(f"3MT fit, {seeds} seeds, 3 s ramp-up, noise 2 W per second (Sub 9: 0.3 W)")
    header = ("Sub", 4), ("CP true", 8), ("fit", 8), ("worst", 6), ("naive", 7), ("|", 1)
    header += ("AWC true", 8), ("fit", 7), ("worst%", 6), ("naive", 6), ("|", 1)
    header += ("alpha", 7), ("fit", 8), ("worst%", 6), ("naive", 8)
    print(" ".join(f"{name:>{width}}" for name, width in header))
    for subject, p in TABLE_II.items():
        noise_w = TOLERANCE_NOISE_W if subject == 9 else ERGOMETER_NOISE_W
        fits = [
            fit_three_minute_test(
                *synthetic_three_minute_test(
                    p["cp_w"], p["awc_j"], p["alpha_per_s"], seed=seed, noise_w=noise_w
                )
            )
            for seed in range(seeds)
        ]
        cp = np.array([f.cp_w for f in fits])
        awc = np.array([f.awc_j for f in fits])
        alpha = np.array([f.alpha_per_s for f in fits])
        print(
            f"{subject:>4} {p['cp_w']:8.1f} {cp.mean():8.2f} {np.abs(cp - p['cp_w']).max():6.2f} "
            f"{np.mean([f.cp_naive_w for f in fits]):7.1f} | {p['awc_j']:8.0f} {awc.mean():7.0f} "
            f"{100 * np.abs(awc / p['awc_j'] - 1).max():6.2f} "
            f"{np.mean([f.awc_naive_j for f in fits]):6.0f} | {p['alpha_per_s']:7.4f} "
            f"{alpha.mean():8.5f} {100 * np.abs(alpha / p['alpha_per_s'] - 1).max():6.2f} "
            f"{np.mean([f.alpha_naive_per_s for f in fits]):8.5f}"
        )


def recovery_tests(seeds: int) -> None:
    print(f"\nRecovery fit, {seeds} seeds, noise 2 W (Sub 9: 1 W); saturated tests left out")
    header = ("Sub", 4), ("a true", 7), ("fit", 7), ("worst", 6), ("|", 1), ("b true", 7)
    header += ("fit", 7), ("worst", 6), ("|", 1), ("tests", 5), ("saturated", 9)
    print(" ".join(f"{name:>{width}}" for name, width in header))
    for subject, p in TABLE_II.items():
        a_values, b_values, saturated = [], [], 0
        for seed in range(seeds):
            analyses = []
            for i, (recovery_power_w, recovery_s) in enumerate(PROTOCOLS[subject]):
                time_s, power_w = synthetic_interval_test(
                    p["cp_w"], p["awc_j"], p["alpha_per_s"], p["recovery_a"], p["recovery_b_w"],
                    recovery_power_w=recovery_power_w, recovery_s=recovery_s,
                    seed=10_000 * seed + 100 * subject + i, noise_w=NOISE_W.get(subject, 2.0),
                )  # fmt: skip
                athlete = {k: p[k] for k in ("cp_w", "awc_j", "alpha_per_s")}
                analyses.append(analyse_interval_test(time_s, power_w, **athlete))
            fit = fit_recovery_model(analyses)
            a_values.append(fit.recovery_a)
            b_values.append(fit.recovery_b_w)
            saturated = sum(t.saturated for t in fit.tests)
        a, b = np.array(a_values), np.array(b_values)
        print(
            f"{subject:>4} {p['recovery_a']:7.4f} {a.mean():7.4f} "
            f"{np.abs(a - p['recovery_a']).max():6.4f} | {p['recovery_b_w']:7.1f} {b.mean():7.2f} "
            f"{np.abs(b - p['recovery_b_w']).max():6.2f} | {len(PROTOCOLS[subject]):5d} "
            f"{saturated:9d}"
        )


def fig4_recovery_tests(seeds: int) -> None:
    """The paper's nine interval tests (Fig. 4) per subject with 3-5 W of meter noise on each
    second: the spread of the fitted a and b over the seeds beside the fit's own standard
    errors (root-mean-square over the seeds), and how often a and b fall within 0.01 and 3 W."""
    print(f"\nRecovery fit of the nine Fig. 4 tests, {seeds} seeds, meter noise 3-5 W")
    header = ("Sub", 4), ("a true", 7), ("mean", 7), ("sd", 6), ("rms se", 6), ("worst", 6)
    header += ("±0.01", 6), ("|", 1), ("b true", 7), ("mean", 7), ("sd", 5), ("rms se", 6)
    header += ("worst", 5), ("±3 W", 6), ("|", 1), ("refused", 7)
    print(" ".join(f"{name:>{width}}" for name, width in header))
    for subject, p_get_w in FIG4_P_GET_W.items():
        p = TABLE_II[subject]
        athlete = {k: p[k] for k in ("cp_w", "awc_j", "alpha_per_s")}
        fits, refused = [], 0
        for seed in range(seeds):
            tests = fig4_interval_tests(**p, p_get_w=p_get_w, seed=1000 * subject + seed)
            try:
                analyses = [analyse_interval_test(t.time_s, t.power_w, **athlete) for t in tests]
            except InputError:
                refused += 1
                continue
            fits.append(fit_recovery_model(analyses))
        a = np.array([f.recovery_a for f in fits])
        b = np.array([f.recovery_b_w for f in fits])
        a_se = np.sqrt(np.mean([f.recovery_a_se**2 for f in fits]))
        b_se = np.sqrt(np.mean([f.recovery_b_se_w**2 for f in fits]))
        a_off, b_off = np.abs(a - p["recovery_a"]), np.abs(b - p["recovery_b_w"])
        print(
            f"{subject:>4} {p['recovery_a']:7.4f} {a.mean():7.4f} {a.std(ddof=1):6.4f} "
            f"{a_se:6.4f} {a_off.max():6.4f} {np.mean(a_off <= 0.01):6.1%} | "
            f"{p['recovery_b_w']:7.1f} {b.mean():7.2f} {b.std(ddof=1):5.2f} {b_se:6.2f} "
            f"{b_off.max():5.2f} {np.mean(b_off <= 3.0):6.1%} | {refused:7d}"
        )


if __name__ == "__main__":
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    started = time.perf_counter()
    three_minute_tests(seeds)
    recovery_tests(seeds)
    fig4_recovery_tests(seeds)
    print(f"\n{time.perf_counter() - started:.1f} s")
