"""Compile the Numba kernels of the solver and the simulator before the first real solve.

The kernels are compiled on their first call and cached on disk (`cache=True`), so a fresh
install spends 7-13 s in compilation on its first solve and a new process about 1 s loading the
cache. `ensure_kernels_compiled` does that once per process on a 600 m course (every kernel of
the `default` and `paper` presets and of the simulator, with the argument types of a real
solve) and says how long it took; `solve` calls it and reports the time as `compile_s`, apart
from `solve_time_s`. `make install` runs this module to fill the cache, and the web service
runs it in the background as it starts:

    python -m pacinglab.solver.warmup
"""

from __future__ import annotations

import threading
import time

import numpy as np

_LOCK = threading.RLock()
_STATE = {"compiled": False, "warming": False}


def ensure_kernels_compiled() -> float:
    """Compile (or load from Numba's cache) every kernel once per process; the seconds this
    call spent doing so or waiting for another thread that was (0 once they are ready)."""
    started = time.perf_counter()
    with _LOCK:
        if _STATE["compiled"] or _STATE["warming"]:
            return time.perf_counter() - started
        _STATE["warming"] = True
        try:
            _solve_a_small_course()
            _STATE["compiled"] = True
        finally:
            _STATE["warming"] = False
    return time.perf_counter() - started


def _solve_a_small_course() -> None:
    from pacinglab.physics.course import Course
    from pacinglab.physics.parameters import Physiology, Rider
    from pacinglab.physics.simulate import constant_power_plan, simulate
    from pacinglab.solver.solve import solve

    distance_m = np.arange(0.0, 601.0, 50.0)
    course = Course(distance_m=distance_m, elevation_m=0.02 * distance_m)
    rider = Rider(total_mass_kg=78.0, cda_m2=0.3, crr=0.004)
    physiology = Physiology(cp_w=242.0, awc_j=7841.0, alpha_per_s=0.0441)
    for preset in ("default", "paper"):
        solve(course, rider, physiology, preset=preset, step_m=200.0, v_nodes=4, w_nodes=4,
              insights=preset == "default")  # fmt: skip
    simulate(course, rider, physiology, constant_power_plan(course, 250.0))


def main() -> int:
    """Compile the kernels and say how long it took."""
    seconds = ensure_kernels_compiled()
    print(
        f"solver and simulator kernels ready in {seconds:.1f} s (compiled once into Numba's cache)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
