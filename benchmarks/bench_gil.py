"""Whether a solve lets the other threads of its process run: the longest gap between the ticks
of a thread that wakes every 10 ms (as request handling and a job's lease heartbeat must)
while another thread solves a 25 km course, with the kernels as shipped (`nogil=True`: they
release the GIL while they run) and with copies of the same kernels compiled in this process
without `nogil` (they hold it, as before), called by the very same Python code (`solve`).

The copies replace the four kernels Python calls (`backward_rk4`, `forward_rk4`,
`backward_paper`, the simulator's `_ride`); the kernels those call run inside them, so holding
or releasing the GIL is decided there. Both give the same plan (checked). The gap with the GIL
held is about the longest single kernel call (a whole backward sweep); with it released, the
10 ms sleep plus the moments the solve's own Python code holds the GIL between calls.

Run: PYTHONPATH=backend .venv/bin/python benchmarks/bench_gil.py
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import pacinglab.physics.simulate as simulate_module
import pacinglab.solver.sweeps as sweeps_module
from bench_solver import RIDER, SUB_14, hilly_course
from pacinglab.solver.solve import solve

TICK_S = 0.010
ROUNDS = 2
ENTRY_KERNELS = (
    (sweeps_module, "backward_rk4"),
    (sweeps_module, "forward_rk4"),
    (sweeps_module, "backward_paper"),
    (simulate_module, "_ride"),
)


@contextmanager
def kernels_holding_the_gil() -> Iterator[None]:
    """The entry kernels replaced by copies compiled without `nogil` (and without the disk
    cache, so they never touch the shipped kernels' cache files)."""
    originals = [(module, name, getattr(module, name)) for module, name in ENTRY_KERNELS]
    for module, name, kernel in originals:
        assert kernel.targetoptions.get("nogil"), f"{name} is not compiled with nogil=True"
        options = {k: v for k, v in kernel.targetoptions.items() if k not in ("nogil", "nopython")}
        setattr(module, name, njit(**options)(kernel.py_func))
    try:
        yield
    finally:
        for module, name, kernel in originals:
            setattr(module, name, kernel)


def longest_tick_gap_s(work: Callable[[], object]) -> tuple[float, float, int, object]:
    """Run `work` while a thread sleeps `TICK_S` in a loop: the longest time between two of
    its wake-ups, the work's wall time, the number of ticks, and what the work returned."""
    stop = threading.Event()
    gaps: list[float] = []

    def tick() -> None:
        last = time.perf_counter()
        while not stop.is_set():
            time.sleep(TICK_S)
            now = time.perf_counter()
            gaps.append(now - last)
            last = now

    ticker = threading.Thread(target=tick, name="ticker")
    ticker.start()
    time.sleep(5 * TICK_S)  # the ticker is running before the work starts
    started = time.perf_counter()
    result = work()
    wall_s = time.perf_counter() - started
    stop.set()
    ticker.join()
    return max(gaps), wall_s, len(gaps), result


def main() -> None:
    course = hilly_course(25000.0, 1)
    small = hilly_course(1000.0, 2)
    solve(small, RIDER, SUB_14)  # load the shipped kernels from the cache
    with kernels_holding_the_gil():
        started = time.perf_counter()
        solve(small, RIDER, SUB_14)  # compile the copies
        print(f"copies without nogil compiled in {time.perf_counter() - started:.1f} s")
    idle_gap_s, *_ = longest_tick_gap_s(lambda: time.sleep(1.0))
    print(f"ticks every {TICK_S * 1e3:.0f} ms; idle, the longest gap is {idle_gap_s * 1e3:.1f} ms")
    print("25 km hilly course, default preset, solved in another thread (loaded machine):")
    worst = {"released": [], "held": []}
    plans = {}
    for round_ in range(ROUNDS):
        for mode in ("released", "held"):
            if mode == "held":
                with kernels_holding_the_gil():
                    gap_s, wall_s, ticks, plan = longest_tick_gap_s(
                        lambda: solve(course, RIDER, SUB_14)
                    )
            else:
                gap_s, wall_s, ticks, plan = longest_tick_gap_s(
                    lambda: solve(course, RIDER, SUB_14)
                )
            plans[mode] = plan
            worst[mode].append(gap_s)
            print(f"  round {round_ + 1}, GIL {mode:<8}: longest gap {gap_s * 1e3:7.1f} ms, "
                  f"{ticks:4d} ticks in the solve's {wall_s:.2f} s")  # fmt: skip
    assert np.array_equal(plans["released"].power_w, plans["held"].power_w), "plans differ"
    released, held = min(worst["released"]), min(worst["held"])
    print(f"longest gap (best round): {released * 1e3:.1f} ms with the GIL released, "
          f"{held * 1e3:.1f} ms held: {held / released:.0f}x shorter; the same plan")  # fmt: skip


if __name__ == "__main__":
    main()
