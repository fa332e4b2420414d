"""The finish band's cost and its sensitivities on Nuits-St-Georges – Gevrey-Chambertin (the
Tour de France 2024 stage 7 time trial, its corner caps on), Table II subject 14, `default`.

Times the solve with its band against the same solve without it (median of 5 each,
interleaved, in this process: the target is at most 2×), then checks each sensitivity the band
reads from the solve's cost-to-go against centred re-solves at ±2 % of the parameter (the
what-if table's steps).

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_finish_band.py [COURSE]
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))

from pacinglab.athlete_profile import parse_athlete
from pacinglab.io.courses import read_course
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.sensitivity import resolution_s
from pacinglab.solver.solve import solve_problem

COURSE = (Path(__file__).resolve().parents[2] / "shared/data/courses"
          / "tdf2024_stage07_ITT_Nuits-St-Georges_Gevrey-Chambertin.geojson")  # fmt: skip
ATHLETE = {"name": "Sub 14", "cp_w": 242.0, "awc_j": 7841.0, "alpha_per_s": 0.0441,
           "recovery_a": 0.0772, "recovery_b_w": 222.5, "cp_se_w": 2.0, "awc_se_j": 300.0,
           "alpha_se_per_s": 0.002, "recovery_a_se": 0.004, "recovery_b_se_w": 3.0}  # fmt: skip
STEP = 0.02  # the what-if table's default steps (`pacinglab.solver.sensitivity.DEFAULT_CHANGES`)
RIDER_KEYS = ("cda_m2", "total_mass_kg", "crr")
CHECKED = ("cp_w", "awc_j", "recovery_a", "recovery_b_w", *RIDER_KEYS)


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else COURSE
    if not path.exists():
        print(f"{path} is absent: give a course file")
        return
    request = SolveRequest.from_options(read_course(path), parse_athlete(ATHLETE), {}).validate()

    def run(uncertainties):
        settings = request.solve_settings()
        return solve_problem(
            request.problem, time_without_limits=True, uncertainties=uncertainties, **settings
        )[0]

    run(None)  # compile and warm the caches
    plain_s, band_s, banded = [], [], None
    for _ in range(5):
        for times, uncertainties in ((plain_s, None), (band_s, request.uncertainties)):
            started = time.perf_counter()
            solution = run(uncertainties)
            times.append(time.perf_counter() - started)
            if uncertainties is not None:
                banded = solution
    plain, band = statistics.median(plain_s), statistics.median(band_s)
    low, high = banded.finish_band_s
    print(
        f"{path.name}: finish {banded.total_time_s:.1f} s, band {low:.1f}–{high:.1f} s "
        f"(σ {banded.finish_uncertainty['sigma_s']:.1f} s)"
    )
    print(
        f"solve {plain:.2f} s, with its band {band:.2f} s (median of 5 each): ratio "
        f"{band / plain:.2f} (target ≤ 2)"
    )

    resolution = resolution_s(banded)
    print(f"sensitivities against re-solves at ±{STEP:.0%} (resolution {resolution:.1f} s):")
    terms = {term["parameter"]: term for term in banded.finish_uncertainty["terms"]}
    for name in CHECKED:
        owner = request.rider if name in RIDER_KEYS else request.physiology
        value = getattr(owner, name)
        finishes = []
        for sign in (1.0, -1.0):
            changed = dataclasses.replace(owner, **{name: value * (1.0 + sign * STEP)})
            which = "rider" if name in RIDER_KEYS else "physiology"
            problem = dataclasses.replace(request.problem, **{which: changed})
            solution = solve_problem(problem, **request.solve_settings())[0]
            finishes.append(solution.total_time_s)
        step = STEP * value
        re_solved = (finishes[0] - finishes[1]) / (2.0 * step)
        tolerance = 0.2 * abs(re_solved) + resolution / (2.0 * step)
        slope = terms[name]["s_per_unit"]
        verdict = "within" if abs(slope - re_solved) <= tolerance else "OUTSIDE"
        more_s, less_s = (finish - banded.total_time_s for finish in finishes)
        print(f"  {name:<13} band {slope:11.5g}  re-solves {re_solved:11.5g} s/unit "
              f"({more_s:+6.1f} s, {less_s:+6.1f} s) {verdict} 20 % + resolution")  # fmt: skip


if __name__ == "__main__":
    main()
