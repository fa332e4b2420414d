"""The default what-if table (7 parameters × 2 steps) on a generated 25 km course at the
`default` preset against one solve of the same course, in the same process.

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_whatif.py
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_solver import hilly_course
from pacinglab.athlete_profile import parse_athlete
from pacinglab.solver.request import SolveRequest
from pacinglab.solver.sensitivity import what_if

from timing import best_of

ATHLETE = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5,
           "alpha_per_s": 0.0441, "mass_kg": 62.0}  # fmt: skip


def main() -> None:
    course = hilly_course(25000.0, 1)
    request = SolveRequest.from_options(course, parse_athlete(ATHLETE), {}).validate()
    SolveRequest.from_options(hilly_course(1000.0, 2), request.athlete, {}).solve()  # compile
    before_s = best_of(2, request.solve)
    tables = []
    table_s = best_of(2, lambda: tables.append(what_if(request)))
    table = tables[-1]
    after_s = best_of(2, request.solve)
    solve_s = min(before_s, after_s)  # the machine is shared: the least disturbed solve
    print(f"25 km hilly course, default preset: one solve {solve_s:.2f} s (best of 2 before "
          f"and 2 after); what-if table of {len(table.rows)} rows {table_s:.2f} s (best of 2), its "
          f"base solve {table.base_solve_s:.2f} s; ratio {table_s / solve_s:.2f} "
          "(14 independent solves and the base: 15)")  # fmt: skip
    for row in table.rows:
        print(f"  {row.parameter:<18} {row.change:>4}  {row.total_time_s:8.1f} s  "
              f"{row.delta_s:+6.1f} s")  # fmt: skip


if __name__ == "__main__":
    main()
