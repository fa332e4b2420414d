"""The solution of a pacing problem and its versioned JSON format (`pacinglab.solution` v1).

The JSON document, which the pacing-plan exports read:

    {
      "format": "pacinglab.solution", "version": 1,
      "distance_m": [N + 1 step edges from the start of the solve, m],
      "power_w":    [N pedal powers, constant on each step, W],
      "speed_mps":  [N + 1 speeds at the edges, m/s],
      "w_j":        [N + 1 W' balances at the edges, J],
      "time_s":     [N + 1 elapsed times at the edges, s],
      "mode":       [N modes of the optimal control (Eq. 34): max|singular|cp|coast|recover],
      "total_time_s": finish time replayed by the accurate simulator, s,
      "dp_time_s":  the DP's own estimate of it, s,
      "preset": "paper|default|fine", "grid": {...}, "start": {"distance_m", "v_mps", "w_j"},
      "solve_time_s": wall time of the solve, s,
      "compile_s": time spent before it compiling or loading the Numba kernels (0 once the
                   process has them; `pacinglab.solver.warmup`), s, "notes": [...]
    }

`distance_m` counts from the course start, so a re-plan from 12.3 km starts at 12300.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

FORMAT_NAME = "pacinglab.solution"
FORMAT_VERSION = 1

MODES = ("max", "singular", "cp", "coast", "recover")
"""Modes of the optimal control (the paper's Eq. 34): `max` the power limit CP + alpha·w (or the
absolute cap) is active; `singular` constant speed (power follows the grade); `cp` riding at CP;
`coast` zero power; `recover` below CP but above zero, refilling the tank."""


@dataclass(frozen=True)
class PacingSolution:
    """An optimal pacing plan: power per step and the states it leads to."""

    distance_m: np.ndarray
    power_w: np.ndarray
    speed_mps: np.ndarray
    w_j: np.ndarray
    time_s: np.ndarray
    mode: tuple[str, ...]
    total_time_s: float
    dp_time_s: float
    preset: str
    grid: dict[str, Any]
    start: dict[str, float]
    solve_time_s: float
    notes: tuple[str, ...] = field(default_factory=tuple)
    compile_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The versioned JSON document (module docstring)."""
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "distance_m": self.distance_m.tolist(),
            "power_w": self.power_w.tolist(),
            "speed_mps": self.speed_mps.tolist(),
            "w_j": self.w_j.tolist(),
            "time_s": self.time_s.tolist(),
            "mode": list(self.mode),
            "total_time_s": self.total_time_s,
            "dp_time_s": self.dp_time_s,
            "preset": self.preset,
            "grid": dict(self.grid),
            "start": dict(self.start),
            "solve_time_s": self.solve_time_s,
            "compile_s": self.compile_s,
            "notes": list(self.notes),
        }
