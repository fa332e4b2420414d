"""Once per process: the compilation (or the load from Numba's cache) of the solver's and the
simulator's kernels, timed; of several threads asking at once, the first does it and the others
wait for it (`pacinglab.solver.solve.ensure_kernels_compiled` says what is compiled,
`pacinglab.solver.warmup` why)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

_LOCK = threading.RLock()
_STATE = {"compiled": False, "warming": False}


def compiled_once(compile_kernels: Callable[[], None]) -> float:
    """Run `compile_kernels` unless this process has run it (or is running it, on this thread:
    it may solve, and a solve asks again); the seconds this call spent doing so or waiting for
    another thread that was (0 once the kernels are ready)."""
    started = time.perf_counter()
    with _LOCK:
        if _STATE["compiled"] or _STATE["warming"]:
            return time.perf_counter() - started
        _STATE["warming"] = True
        try:
            compile_kernels()
            _STATE["compiled"] = True
        finally:
            _STATE["warming"] = False
    return time.perf_counter() - started
