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
      "preset": "paper|default|fine", "grid": {...},
      "start": {"distance_m", "v_mps", "w_j", "elapsed_s"},
      "solve_time_s": wall time of the solve, s,
      "compile_s": time spent before it compiling or loading the Numba kernels (0 once the
                   process has them; `pacinglab.solver.warmup`), s, "notes": [...],
      "provenance": {"solver_version", "course": {"id", "name", "length_m", "points", "sha256"},
                     "athlete": {the athlete profile}, "options": {the options as validated}},
      "constraint": {"reserve_j", "max_avg_power_w", "target_time_s": the bounds asked for (null:
                     none), "reserve_left_j", "average_power_w", "work_j", "finish_time_s": what
                     the plan achieves, "fastest_time_s": the time of the fastest plan (μ = 0),
                     "work_weight_s_per_j": the multiplier μ found, "method": "fastest" (the
                     bound is slack, μ = 0), "multiplier" (the plan of μ) or "mixture" (two
                     plans of the DP mixed where the finish of the plan of μ jumps past the
                     bound, named in the notes; μ is then the segment's |Δt/ΔW|),
                     "sweeps": DP sweeps taken, "coarse_sweeps": those of the search's coarse
                     grid, about 1/15 each}
      "speed_limits": {"lateral_accel_mps2", "braking_mps2", "spin_out_mps" (null: off),
                     "curvature_window_m", "time_s": the finish with the limits,
                     "time_without_s": the finish of the same request without them (null when
                     not solved), "cap_mps": [N caps, the least on each step, null: none],
                     "binding": [{"from_m", "to_m", "cap_mps"}: where the plan rides at a cap],
                     "spin_out_m": the distance ridden at or above spin-out less its taper}
    }

`distance_m` counts from the course start, so a re-plan from 12.3 km starts at 12300; `time_s`
counts from the re-plan's start, and `start.elapsed_s` is the time already ridden to it.
`provenance` (present when the solve came from a `pacinglab.solver.request.SolveRequest`) says
what was solved, so that the solve can be run again and compared. `constraint` is present only
when the solve had one (a finish reserve, a cap on the average power or a target time);
`speed_limits` only when the solve had speed limits (`pacinglab.physics.descents`).
`insights` is present when asked for (`pacinglab.solver.insights`): `distance_m` the N step
starts and `s_per_kj` the seconds saved per extra kJ of W' available there, `km_start_m` the
start of each kilometre and `s_per_w` the seconds saved if the rider could hold 1 W more over it.
`finish_band_s` [low, high] is the finish ± 1σ from the calibration's standard errors and the
rider's stated uncertainties, and `finish_uncertainty` {"sigma_s", "terms": [{"parameter",
"value", "sd", "unit", "s_per_unit", "seconds"}]} what it is made of (`pacinglab.solver.
uncertainty`); both absent where the solve has no band (the paper's grid, a bounded plan).
`SolveRequest.solution_document` (`pacinglab solve` and the API's solves) adds a `wind` object
where a wind is given (`pacinglab.physics.wind`, docs/solver.md); `from_dict` ignores it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pacinglab.errors import InputError
from pacinglab.physics.splits import at_whole_km
from pacinglab.solver.insights import Insights

FORMAT_NAME = "pacinglab.solution"
FORMAT_VERSION = 1

MODES = ("max", "singular", "cp", "coast", "recover")
"""Modes of the optimal control (the paper's Eq. 34): `max` the power limit CP + alpha·w (or the
absolute cap) is active; `singular` constant speed (power follows the grade); `cp` riding at CP;
`coast` zero power; `recover` below CP but above zero, refilling the tank."""


@dataclass(frozen=True)
class KmSplit:
    """One row of the per-km table: the state at `distance_m` and the means since the last row."""

    distance_m: float
    time_s: float
    w_j: float
    mean_power_w: float
    mean_speed_mps: float
    modes: tuple[str, ...]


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
    provenance: dict[str, Any] = field(default_factory=dict)
    constraint: dict[str, Any] = field(default_factory=dict)
    insights: Insights | None = None
    speed_limits: dict[str, Any] = field(default_factory=dict)
    finish_band_s: tuple[float, float] | None = None
    finish_uncertainty: dict[str, Any] = field(default_factory=dict)

    def km_splits(self) -> list[KmSplit]:
        """The plan at every whole kilometre after its start, and at the finish.

        The state is known at the step edges; between two edges it is interpolated linearly in
        distance: the elapsed time, the W' balance and the work done, W = Σ P_i·Δt_i (power is
        constant on a step). A split's mean power is its work over its time, its mean speed its
        length over its time, and its modes those of the steps it overlaps, in riding order.
        """
        edges_m = self.distance_m
        seconds = np.diff(self.time_s)
        work_j = np.concatenate(([0.0], np.cumsum(self.power_w * seconds)))
        marks_m, at = at_whole_km(edges_m, time_s=self.time_s, w_j=self.w_j, work_j=work_j)
        splits = []
        from_m, from_s, from_j = float(edges_m[0]), float(self.time_s[0]), 0.0
        rows = zip(marks_m, at["time_s"], at["w_j"], at["work_j"], strict=True)
        for to_m, to_s, to_w_j, to_j in rows:
            steps = np.flatnonzero((edges_m[:-1] < to_m) & (edges_m[1:] > from_m))
            modes = tuple(dict.fromkeys(self.mode[i] for i in steps))
            elapsed_s = max(float(to_s) - from_s, 1e-9)
            splits.append(
                KmSplit(
                    distance_m=float(to_m),
                    time_s=float(to_s),
                    w_j=float(to_w_j),
                    mean_power_w=(float(to_j) - from_j) / elapsed_s,
                    mean_speed_mps=(float(to_m) - from_m) / elapsed_s,
                    modes=modes,
                )
            )
            from_m, from_s, from_j = float(to_m), float(to_s), float(to_j)
        return splits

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
            **({"provenance": dict(self.provenance)} if self.provenance else {}),
            **({"constraint": dict(self.constraint)} if self.constraint else {}),
            **({"insights": self.insights.to_dict()} if self.insights is not None else {}),
            **({"speed_limits": dict(self.speed_limits)} if self.speed_limits else {}),
            **(
                {
                    "finish_band_s": list(self.finish_band_s),
                    "finish_uncertainty": dict(self.finish_uncertainty),
                }
                if self.finish_band_s is not None
                else {}
            ),
        }

    @classmethod
    def from_dict(cls, document: dict[str, Any], *, source: str = "the solution") -> PacingSolution:
        """The solution of a versioned JSON document (module docstring), as `to_dict` writes it.

        Refuses a document of another format or version, or one without a field, naming what
        is wrong; `source` names the document in the message.
        """
        if not isinstance(document, dict):
            raise InputError(
                f"{source} is not a {FORMAT_NAME} document: its top level is "
                f"{type(document).__name__}, not an object"
            )
        kind = (document.get("format"), document.get("version"))
        if kind != (FORMAT_NAME, FORMAT_VERSION):
            raise InputError(
                f"{source} is format {kind[0]!r} version {kind[1]!r}; "
                f"expected {FORMAT_NAME!r} version {FORMAT_VERSION}"
            )
        missing = [name for name in _DOCUMENT_FIELDS if name not in document]
        if missing:
            raise InputError(f"{source} lacks {', '.join(missing)}")
        return cls(
            distance_m=np.asarray(document["distance_m"], dtype=np.float64),
            power_w=np.asarray(document["power_w"], dtype=np.float64),
            speed_mps=np.asarray(document["speed_mps"], dtype=np.float64),
            w_j=np.asarray(document["w_j"], dtype=np.float64),
            time_s=np.asarray(document["time_s"], dtype=np.float64),
            mode=tuple(document["mode"]),
            total_time_s=float(document["total_time_s"]),
            dp_time_s=float(document["dp_time_s"]),
            preset=str(document["preset"]),
            grid=dict(document["grid"]),
            start=dict(document["start"]),
            solve_time_s=float(document["solve_time_s"]),
            notes=tuple(document.get("notes") or ()),
            compile_s=float(document.get("compile_s") or 0.0),
            provenance=dict(document.get("provenance") or {}),
            constraint=dict(document.get("constraint") or {}),
            insights=(
                Insights.from_dict(document["insights"], float(document["distance_m"][-1]))
                if document.get("insights")
                else None
            ),
            speed_limits=dict(document.get("speed_limits") or {}),
            finish_band_s=(
                (float(document["finish_band_s"][0]), float(document["finish_band_s"][1]))
                if document.get("finish_band_s")
                else None
            ),
            finish_uncertainty=dict(document.get("finish_uncertainty") or {}),
        )


_DOCUMENT_FIELDS = (
    "distance_m",
    "power_w",
    "speed_mps",
    "w_j",
    "time_s",
    "mode",
    "total_time_s",
    "dp_time_s",
    "preset",
    "grid",
    "start",
    "solve_time_s",
)
