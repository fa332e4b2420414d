"""The reason for each kilometre of a comparison, in a coach's words, read off both rides on
the common grid: coasting where the other pedals, the power difference where it costs most (on
the climb, the flat or the descent), an empty tank, the W' carried into what follows or left
unspent at the finish."""

from __future__ import annotations

import math

import numpy as np

from pacinglab.analysis.traces import GridRide, mean_power_w

COAST_W = 20.0
"""Below this mean power (W) over 100 m the rider is coasting."""

COAST_REASON_M = 200.0
"""Coasting (or pedalling) where the other ride does not, over at least this much of a
kilometre (m), is the reason given for it."""

POWER_GAP_W = 5.0
"""A power difference smaller than this (W) is riding the same power."""

W_GAP_J = 500.0
"""A W' difference smaller than this (J) is not worth a coach's attention."""

EMPTY_FRACTION = 0.05
"""A tank below this fraction of the fuller of the two rides' tanks is empty."""

CLIMB_GRADE = 0.02
"""A 100 m cell steeper than this (fraction) is a climb, below its negative a descent."""

EVEN_S = 0.05
"""A kilometre lost or gained by less than this (s) is ridden level."""


def terrain_of(grade: float) -> str:
    """A grade in words: climb, descent or flat (by `CLIMB_GRADE`)."""
    if grade >= CLIMB_GRADE:
        return "climb"
    if grade <= -CLIMB_GRADE:
        return "descent"
    return "flat"


def km_reason(
    labels: tuple[str, str],
    lost_s: float,
    cells: np.ndarray,
    grid_m: np.ndarray,
    cell_grade: np.ndarray | None,
    ref_at: GridRide,
    other_at: GridRide,
    ref_w_j: float | None,
    other_w_j: float | None,
    tank_j: float,
    *,
    last: bool,
    km_end_m: float,
    end_m: float,
) -> str:
    """What the data show about one kilometre, in a coach's words."""
    them = f"the {labels[0]}"
    if lost_s >= EVEN_S:
        head = f"lost {lost_s:.1f} s"
    elif lost_s <= -EVEN_S:
        head = f"gained {-lost_s:.1f} s"
    else:
        head = f"level with {them}"
    clauses = []

    if other_at.w_j is not None and cells.size and math.isfinite(tank_j):
        points = np.append(cells, cells[-1] + 1)
        lowest = int(points[np.argmin(other_at.w_j[points])])
        other_low_j = float(other_at.w_j[lowest])
        ref_low_j = math.inf if ref_at.w_j is None else float(np.min(ref_at.w_j[points]))
        if other_low_j <= EMPTY_FRACTION * tank_j < ref_low_j:
            clauses.append(
                f"ran out of W' ({other_low_j / 1000:.1f} kJ left at "
                f"{grid_m[lowest] / 1000:.1f} km)"
            )

    if ref_at.power_w is not None and other_at.power_w is not None and cells.size:
        clause = _power_clause(them, cells, grid_m, cell_grade, ref_at, other_at)
        if clause is not None:
            clauses.append(clause)

    if ref_w_j is not None and other_w_j is not None:
        more_j = other_w_j - ref_w_j
        if last and more_j >= W_GAP_J:
            clauses.append(f"finished with {more_j / 1000:.1f} kJ of W' unspent")
        elif not last and more_j <= -W_GAP_J:
            clauses.append(
                f"had {-more_j / 1000:.1f} kJ less W' "
                f"for {_what_follows(grid_m, cell_grade, km_end_m, end_m)}"
            )
        elif not last and more_j >= W_GAP_J:
            clauses.append(f"kept {more_j / 1000:.1f} kJ more W' than {them}")

    if not clauses and other_at.speed_mps is not None and ref_at.speed_mps is not None:
        slower = float(np.mean(ref_at.speed_mps[cells]) - np.mean(other_at.speed_mps[cells]))
        if abs(slower) * 3.6 >= 0.05:
            side = "slower" if slower > 0 else "faster"
            clauses.append(f"rode {abs(slower) * 3.6:.1f} km/h {side} than {them}")
    if not clauses:
        return head
    body = clauses[0] if len(clauses) == 1 else ", ".join(clauses[:-1]) + " and " + clauses[-1]
    return f"{head}: {body}"


def _power_clause(
    them: str,
    cells: np.ndarray,
    grid_m: np.ndarray,
    cell_grade: np.ndarray | None,
    ref_at: GridRide,
    other_at: GridRide,
) -> str | None:
    """Coasting against pedalling, else the power gap where it costs most (by terrain); None
    where no terrain of the kilometre was ridden in time by both rides (a clock that stood
    still: no mean power to compare)."""
    ref_power = ref_at.power_w[cells]
    other_power = other_at.power_w[cells]
    coasting = cells[(other_power < COAST_W) & (ref_power >= COAST_W)]
    pedalling = cells[(other_power >= COAST_W) & (ref_power < COAST_W)]
    if _cells_m(grid_m, coasting) >= COAST_REASON_M:
        return (
            f"coasted {_cells_m(grid_m, coasting):.0f} m where {them} pedals at "
            f"{mean_power_w(ref_at, coasting):.0f} W{_place(grid_m, cell_grade, coasting)}"
        )
    if _cells_m(grid_m, pedalling) >= COAST_REASON_M:
        return (
            f"pedalled at {mean_power_w(other_at, pedalling):.0f} W where {them} coasts to "
            f"refill W'{_place(grid_m, cell_grade, pedalling)}"
        )
    terrains = (
        np.full(cells.size, "")
        if cell_grade is None
        else np.array([terrain_of(grade) for grade in cell_grade[cells]])
    )
    best, best_weight = None, -1.0
    for terrain in dict.fromkeys(terrains.tolist()):
        group = cells[terrains == terrain]
        other_w, ref_w = mean_power_w(other_at, group), mean_power_w(ref_at, group)
        if other_w is None or ref_w is None:
            continue
        gap_w = other_w - ref_w
        weight = abs(gap_w) * float(other_at.cell_s[group].sum())
        if weight > best_weight:
            best, best_weight = (group, gap_w), weight
    if best is None:
        return None
    group, gap_w = best
    where = _place(grid_m, cell_grade, group)
    if gap_w >= POWER_GAP_W:
        return f"went {gap_w:.0f} W above {them}{where}"
    if gap_w <= -POWER_GAP_W:
        return f"rode {-gap_w:.0f} W below {them}'s power{where}"
    return f"held {them}'s power (within {POWER_GAP_W:.0f} W)"


def _cells_m(grid_m: np.ndarray, cells: np.ndarray) -> float:
    return float(np.sum(grid_m[cells + 1] - grid_m[cells])) if cells.size else 0.0


def _place(grid_m: np.ndarray, cell_grade: np.ndarray | None, cells: np.ndarray) -> str:
    """' on the climb at 3.2 km' for the first of some cells (' at 3.2 km' without grades)."""
    at = f" at {grid_m[cells[0]] / 1000:.1f} km"
    if cell_grade is None:
        return at
    terrains = [terrain_of(grade) for grade in cell_grade[cells]]
    terrain = max(set(terrains), key=terrains.count)
    return f" on the {terrain}{at}"


def _what_follows(
    grid_m: np.ndarray, cell_grade: np.ndarray | None, from_m: float, end_m: float
) -> str:
    """'the rest of the climb' when on one, 'the climb at 4.1 km' (the next), else 'the last
    1.5 km'."""
    if cell_grade is not None:
        ahead = np.flatnonzero((grid_m[:-1] >= from_m - 1e-9) & (cell_grade >= CLIMB_GRADE))
        on_a_climb = ahead.size and grid_m[ahead[0]] <= from_m + 1e-9 and ahead[0] > 0
        if on_a_climb and cell_grade[ahead[0] - 1] >= CLIMB_GRADE:
            return "the rest of the climb"
        if ahead.size:
            return f"the climb at {grid_m[ahead[0]] / 1000:.1f} km"
    return f"the last {(end_m - from_m) / 1000:.1f} km"
