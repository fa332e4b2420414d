"""Compile the Numba kernels of the solver and the simulator before the first real solve.

The kernels are compiled on their first call and cached on disk (`cache=True`), so a fresh
install spends 7-13 s in compilation on its first solve and a new process about 1 s loading the
cache. `ensure_kernels_compiled` does that once per process on a 600 m course (every kernel of
the `default` and `paper` presets and of the simulator, with the argument types of a real
solve) and says how long it took (`pacinglab.solver.solve.ensure_kernels_compiled`, once per
process by `pacinglab.solver.compile_once`); `solve` calls it and reports the time as
`compile_s`, apart from `solve_time_s`. `make install` runs this module to fill the cache,
and the web service runs it in the background as it starts:

    python -m pacinglab.solver.warmup
"""

from __future__ import annotations


def ensure_kernels_compiled() -> float:
    """`pacinglab.solver.solve.ensure_kernels_compiled`, the solver imported only once this is
    called (the web service calls it on a thread of its own as it starts)."""
    from pacinglab.solver import solve

    return solve.ensure_kernels_compiled()


def main() -> int:
    """Compile the kernels and say how long it took."""
    seconds = ensure_kernels_compiled()
    print(
        f"solver and simulator kernels ready in {seconds:.1f} s (compiled once into Numba's cache)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
