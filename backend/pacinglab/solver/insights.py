"""Where watts matter most: the marginal values of energy and power along the optimal plan.

Both are read from the DP's cost-to-go J_k(v, w) of the backward sweep (Eq. 39-40) along the
forward path (v_k, w_k, u_k), in one pass of `pacinglab.solver.dp.marginal_values`:

* `s_per_kj` at the start of step k: the seconds saved per extra kJ of W' available there,
  every later choice re-optimised, −1000·∂J_k/∂w at (v_k, w_k). This is the co-state λ₃ of
  the paper's Eq. (20) (the cost-to-go's slope in w), constant where the limit of Eq. (5) is
  not active (λ̇₃ = α·μ). On the W' grid: the centred difference over ±Δw where both lie on it,
  one-sided from below at a full tank (the start, and wherever the tank is full).
* `s_per_w` per kilometre: the seconds saved if the rider could hold 1 W more over that km,
  every choice re-optimised: a power of 1 W added at the pedals on every step inside the km
  (a share of it on a step the km's end cuts) that moves the bicycle (Eq. 9) and costs no W'
  (Eq. 10 sees the planned power); equivalently, to first order, 1 W × the km's duration of
  extra W' that can only be spent there, on 1 W more. The power limit of Eq. (5) and the cap
  move up by the same watt. By the envelope theorem each step's share is the derivative of the
  step's cost, Δt_k + J_{k+1}(v_{k+1}, w_{k+1}), at the path's power (the re-optimised later
  choices change J only to second order): a centred difference over ±`EXTRA_POWER_W`.

The `paper` preset has none: its next state is rounded to the nearest node, so its J has steps
in w rather than a slope. With a cap on the average power or a target time, J is the cost
t + μ·W the plan minimises (`pacinglab.solver.solve`), at the multiplier μ found: the values
are then in that cost's seconds, the bound held by μ rather than searched again.

Re-solves from the DP's own states (`solve`'s start options) and with a watt more over a km
(`tests/support/solver_reference.py`) are what the values are checked against (finite differences,
`tests/test_insights.py`, `benchmarks/bench_insights.py`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pacinglab.physics.splits import km_marks_m

EXTRA_POWER_W = 1.0
"""The ± of the centred difference of a step's cost in the extra power, W: RK4 and Eq. (10)
are smooth in the power on that scale (the finite-difference check re-solves with ±5 W)."""


@dataclass(frozen=True)
class Insights:
    """The marginal values of a plan (module docstring): `s_per_kj` at the N step starts
    `distance_m`, `s_per_w` per kilometre from `km_start_m` to `km_end_m` (the last one ends at
    the finish). `dp_speed_mps` and `dp_w_j` are the DP's own states at the step starts, where
    the values were read (the solution's `speed_mps` and `w_j` are its replay's); a document
    read back has none."""

    distance_m: np.ndarray
    s_per_kj: np.ndarray
    km_start_m: np.ndarray
    km_end_m: np.ndarray
    s_per_w: np.ndarray
    dp_speed_mps: np.ndarray | None = None
    dp_w_j: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """The solution document's `insights` object (NaN, where J was infeasible: null)."""
        return {
            "distance_m": self.distance_m.tolist(),
            "s_per_kj": _numbers(self.s_per_kj),
            "km_start_m": self.km_start_m.tolist(),
            "s_per_w": _numbers(self.s_per_w),
        }

    @classmethod
    def from_dict(cls, document: dict[str, Any], end_m: float) -> Insights:
        """The insights of a solution document's `insights` object; `end_m` the finish."""
        starts = np.asarray(document["km_start_m"], dtype=np.float64)
        return cls(
            distance_m=np.asarray(document["distance_m"], dtype=np.float64),
            s_per_kj=_array(document["s_per_kj"]),
            km_start_m=starts,
            km_end_m=np.append(starts[1:], end_m),
            s_per_w=_array(document["s_per_w"]),
        )


def _numbers(values: np.ndarray) -> list[float | None]:
    return [float(x) if math.isfinite(x) else None for x in values]


def _array(values: list[float | None]) -> np.ndarray:
    return np.array([math.nan if x is None else x for x in values], dtype=np.float64)


def km_segments(edges_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kilometres of a plan with step edges `edges_m`: from its start to the first whole
    km of the course, then from each whole km to the next, the last one to the finish (the
    rows of the per-km table, `pacinglab.physics.splits.km_marks_m`)."""
    start_m, end_m = float(edges_m[0]), float(edges_m[-1])
    ends = km_marks_m(start_m, end_m)
    return np.concatenate(([start_m], ends[:-1])), ends


def step_shares(edges_m: np.ndarray, from_m: float, to_m: float) -> np.ndarray:
    """The fraction of each step's length (N) that lies between `from_m` and `to_m`."""
    low = np.maximum(edges_m[:-1], from_m)
    high = np.minimum(edges_m[1:], to_m)
    return np.clip(high - low, 0.0, None) / np.diff(edges_m)


def insights_along(
    edges_m: np.ndarray,
    cost_s: np.ndarray,
    v_low_mps: np.ndarray,
    v_spacing_mps: np.ndarray,
    w_spacing_j: float,
    power_w: np.ndarray,
    speed_mps: np.ndarray,
    w_j: np.ndarray,
    pieces: Any,
    rider: Any,
    physiology: Any,
    numerics: Any,
) -> Insights:
    """The insights of a forward path (N powers, N + 1 DP states) on its cost-to-go `cost_s`
    (N + 1, n_v, n_w) with the speed grids (v_low, v_spacing per edge) and W' spacing it was
    swept on; the kernels' tuples as `pacinglab.solver.dp` takes them."""
    from pacinglab.solver.dp import marginal_values

    n_steps = power_w.size
    s_per_j = np.empty(n_steps)
    s_per_w_step = np.empty(n_steps)
    marginal_values(
        cost_s,
        np.ascontiguousarray(v_low_mps, dtype=np.float64),
        np.ascontiguousarray(v_spacing_mps, dtype=np.float64),
        float(w_spacing_j),
        power_w,
        speed_mps,
        w_j,
        EXTRA_POWER_W,
        pieces,
        rider,
        physiology,
        numerics,
        s_per_j,
        s_per_w_step,
    )
    starts, ends = km_segments(edges_m)
    shares = [step_shares(edges_m, a, b) for a, b in zip(starts, ends, strict=True)]
    saved_per_w = 0.0 - np.array([float(np.dot(share, s_per_w_step)) for share in shares])
    return Insights(
        distance_m=edges_m[:-1].copy(),
        s_per_kj=0.0 - 1000.0 * s_per_j,  # 0.0 - x: no -0.0 where J is flat
        km_start_m=starts,
        km_end_m=ends,
        s_per_w=saved_per_w,
        dp_speed_mps=speed_mps[:-1].copy(),
        dp_w_j=w_j[:-1].copy(),
    )
