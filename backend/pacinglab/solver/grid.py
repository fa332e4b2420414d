"""The solver's grids (`PRESETS`) and the rules of their options, without the kernels: checking a
request's grid never loads Numba.

Grids (`PRESETS`):

* `paper`: Section VII exactly: Δs = 100 m, 32 speeds 0.1-16 m/s, 100 energies 0-AWC,
  298 powers 0-594 W, Euler, nearest node. Kept to compare with the paper; v ≤ 16 m/s is what
  makes it coast on descents. Its forward sweep is the common RK4 one on its value function.
* `default`: Δs = 100 m, 25 speeds per step on an adaptive band, 33 energies, 33 powers plus the
  Eq. (34) modes and golden-section refinement, RK4 through every course section.
* `fine`: Δs = 50 m, 41 speeds, 49 energies, 49 powers, more refinement.

The speed band of each step comes from the grade around it (±500 m): from half the steady
speed at min(CP, u_cap) on the steepest part to 1.1 × the steady speed at u_cap on the
fastest part + 1 m/s (u_cap the largest power the athlete can produce), so a 20 % climb at
2 m/s and a descent at 22 m/s both sit inside it. Below the band a state counts as infeasible;
above it J is clamped (pessimistic). When the forward path runs within half a node of a band
edge the band is widened by 50 % there and the problem solved again (at most twice).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from pacinglab.ranges import (
    check_field,
    check_nodes,
    check_preset,
)


@dataclass(frozen=True)
class SolverGrid:
    """A DP grid: step length, nodes in v, w and u, and the transition scheme.

    `scheme` is "rk4" (RK4 through the course sections, bilinear cost-to-go) or "paper" (Euler,
    nearest node, fixed v grid `paper_v_min_mps`-`paper_v_max_mps` and u grid 0-`paper_u_max_w`).
    `refine_iterations` golden-section steps refine the best tabled power (rk4 only).
    """

    step_m: float
    v_nodes: int
    w_nodes: int
    u_nodes: int
    scheme: str = "rk4"
    refine_iterations: int = 4
    max_substep_m: float = 25.0
    paper_v_min_mps: float = 0.1
    paper_v_max_mps: float = 16.0
    paper_u_max_w: float = 594.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "step_m": self.step_m,
            "v_nodes": self.v_nodes,
            "w_nodes": self.w_nodes,
            "u_nodes": self.u_nodes,
            "scheme": self.scheme,
            "refine_iterations": self.refine_iterations,
            "max_substep_m": self.max_substep_m,
        }


PRESETS: dict[str, SolverGrid] = {
    "paper": SolverGrid(100.0, 32, 100, 298, scheme="paper", refine_iterations=0),
    "default": SolverGrid(100.0, 25, 33, 33, refine_iterations=4),
    "fine": SolverGrid(50.0, 41, 49, 49, refine_iterations=6),
}


SPEED_WINDOW_M = 500.0
"""The speed band at an edge covers the steady speeds within this distance either side."""


LOW_SPEED_FACTOR = 0.5


HIGH_SPEED_FACTOR = 1.1


HIGH_SPEED_MARGIN_MPS = 1.0


BAND_WIDENING = 1.5


MAX_BAND_WIDENINGS = 2


EDGE_SNAP_FRACTION = 0.25
"""A step edge moves to a course point within this fraction of the step length."""


def grid_from_options(
    preset: str,
    step_m: float | None,
    v_nodes: int | None,
    w_nodes: int | None,
    u_nodes: int | None,
) -> SolverGrid:
    """The grid of `preset` with its overrides, checked by the rules of every solve request
    (`pacinglab.ranges`: the same words as the API's and the CLI's)."""
    grid = PRESETS[check_preset(preset, PRESETS)]
    if step_m is not None:
        grid = replace(grid, step_m=check_field("step_m", step_m))
    for name, value in (("v_nodes", v_nodes), ("w_nodes", w_nodes), ("u_nodes", u_nodes)):
        if value is not None:
            grid = replace(grid, **{name: check_nodes(name, value)})
    return grid


FINISH_RESERVE_MARGIN_J = 10.0
"""A finish reserve R is planned as R + this, so that the plan as ridden by the simulator
(which integrates Eq. 10 more finely than the DP's steps) still ends with at least R."""


def _energy_grid(awc_j: float, w_nodes: int, reserve_j: float | None) -> tuple[float, int, int]:
    """The W' nodes w = j·Δw, j < n, and the first node of the finish reserve: Δw = AWC/(n − 1)
    without a reserve; with one, Δw as near that as makes R + `FINISH_RESERVE_MARGIN_J` a node
    (so that J_N = ∞ below it is exact under bilinear interpolation) and the top node ≥ AWC."""
    spacing = max(awc_j / (w_nodes - 1), 1e-12)
    if not reserve_j:
        return spacing, w_nodes, 0
    planned = min(float(reserve_j) + FINISH_RESERVE_MARGIN_J, awc_j)
    node = max(1, round(planned / spacing))
    spacing = planned / node
    return spacing, math.ceil(awc_j / spacing - 1e-9) + 1, node


def _paper_powers(grid: SolverGrid) -> np.ndarray:
    return np.linspace(0.0, grid.paper_u_max_w, grid.u_nodes)


class SpeedBand(NamedTuple):
    """The speed nodes of every step edge k: v = v_low[k] + i·v_spacing[k], i < `nodes`."""

    v_low_mps: np.ndarray
    v_spacing_mps: np.ndarray
    nodes: int
