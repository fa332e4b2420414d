"""What-ifs in one call: how much time each small change of the athlete or the day is worth.

For a base request (course, athlete, options) and a list of changes — an athlete-file key or
`headwind_mps`, changed by a percentage (`-2%`, `+5%`) or by an absolute step (`-1`, in the
key's unit) — `what_if` solves the base problem once and then each changed problem, and
returns the finish time of each with its difference from the base (`WhatIfTable`).

`mass_kg` is the rider's mass (the bike's is `bike_mass_kg`; Eq. 9 sees their sum,
`Rider.total_mass_kg`);
`headwind_mps` is a uniform wind along the direction of travel, positive against the rider
(`Conditions.headwind_mps`, added on every section, with or without headings), on top of the
day's wind.

Each changed problem is the same DP as a separate solve (`pacinglab.solver.solve`), with the
compiled kernels, and warm-started from the base solution (`WarmStart`): its backward sweep
runs on the `NEAR_SPEED_NODES` (4) nodes of the base's speed grid around the base path, a
small change moving the optimal path by less than a node, then on 8 nodes around its own path
where that comes near the narrow band's edge, then on the whole grid. The rows share the
base's speed nodes, so their differences are not blurred by grids that move from row to row.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pacinglab.athlete_profile import MODEL_NUMBERS, parse_athlete
from pacinglab.errors import InputError
from pacinglab.solver.request import SolveRequest

if TYPE_CHECKING:
    from pacinglab.solver.solve import WarmStart

HEADWIND = "headwind_mps"

WHAT_IF_KEYS: tuple[str, ...] = (
    *(key for key in MODEL_NUMBERS if key != "p_get_w"),
    HEADWIND,
)
"""The keys a what-if can change: every number of the athlete file the solver uses (not
`p_get_w`, which only sets test protocols) and the uniform `headwind_mps`."""

DEFAULT_CHANGES: tuple[str, ...] = (
    "cda_m2=-2%", "cda_m2=+2%", "mass_kg=-2%", "mass_kg=+2%", "cp_w=-2%", "cp_w=+2%",
    "awc_j=-2%", "awc_j=+2%", "crr=-2%", "crr=+2%", "air_density_kg_m3=-2%",
    "air_density_kg_m3=+2%", "headwind_mps=-1", "headwind_mps=+1",
)  # fmt: skip
"""The table without `--vary`: ±2 % of six athlete numbers and ±1 m/s of headwind."""

WORTH_STEPS: dict[str, tuple[float, str]] = {
    "cda_m2": (0.01, "m²"),
    "mass_kg": (1.0, "kg"),
    "bike_mass_kg": (1.0, "kg"),
    "cp_w": (10.0, "W"),
    "awc_j": (1000.0, "J"),
    "alpha_per_s": (0.001, "1/s"),
    "recovery_a": (0.01, ""),
    "recovery_b_w": (10.0, "W"),
    "crr": (0.001, ""),
    "drivetrain_efficiency": (0.01, ""),
    "air_density_kg_m3": (0.01, "kg/m³"),
    HEADWIND: (1.0, "m/s"),
}
"""The step in which `WhatIfTable.worth_lines` says what a key is worth, in its unit."""

_CHANGE = re.compile(r"^\s*([+-]?)\s*(\d+(?:\.\d*)?|\.\d+)\s*(%?)\s*$")


@dataclass(frozen=True)
class Change:
    """One what-if: `parameter` changed by `amount`, a fraction of its value when `relative`
    (`-2%` is −0.02), else in its unit; `text` is the change as given."""

    parameter: str
    text: str
    amount: float
    relative: bool

    def applied_to(self, value: float) -> float:
        """The changed value."""
        return value * (1.0 + self.amount) if self.relative else value + self.amount


def parse_change(spec: str) -> Change:
    """`KEY=CHANGE` (`cda_m2=-2%`, `mass_kg=-1`, `headwind_mps=+1`) as a `Change`; InputError
    naming the valid keys or the forms of a change."""
    key, sep, change = spec.partition("=")
    key = key.strip()
    if not sep or key not in WHAT_IF_KEYS:
        what = f"unknown key {key!r}" if sep else f"{spec!r} is not KEY=CHANGE"
        raise InputError(
            f"what-if {what}; the keys are {', '.join(WHAT_IF_KEYS)} (e.g. cda_m2=-2%)"
        )
    match = _CHANGE.match(change)
    if match is None:
        raise InputError(
            f"what-if {key}={change!r}: a change is a percentage such as -2% or +5%, or an "
            f"absolute step in the key's unit such as -1"
        )
    sign, number, percent = match.groups()
    amount = float(number) * (-1.0 if sign == "-" else 1.0)
    if amount == 0.0:
        raise InputError(f"what-if {key}={change.strip()} changes nothing; give a step ≠ 0")
    return Change(key, change.strip(), amount / 100.0 if percent else amount, bool(percent))


@dataclass(frozen=True)
class WhatIfRow:
    """One changed problem: the parameter, the change as given, the changed value, the finish
    time of its optimal plan and the difference from the base (positive: slower), s."""

    parameter: str
    change: str
    value: float
    total_time_s: float
    delta_s: float

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class WhatIfTable:
    """The base finish time, one row per change, and the wall time of the base solve and of
    the whole table (s)."""

    base_time_s: float
    rows: tuple[WhatIfRow, ...]
    base_solve_s: float
    table_s: float
    resolution_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "base_time_s": self.base_time_s,
            "rows": [row.to_dict() for row in self.rows],
            "base_solve_s": self.base_solve_s,
            "table_s": self.table_s,
            "resolution_s": self.resolution_s,
            "notes": self.notes(),
        }

    def notes(self) -> list[str]:
        """A note for each pair of opposite changes (`cp_w=-2%`, `cp_w=+2%`) whose differences
        are lopsided beyond the solve's resolution (`resolution_s`): |Δ₊ + Δ₋| above it, where a
        smooth finish time would give Δ₊ ≈ −Δ₋ for small steps."""
        notes = []
        by_change = {(row.parameter, parse_change(f"{row.parameter}={row.change}")): row
                     for row in self.rows}  # fmt: skip
        for (parameter, change), row in by_change.items():
            if change.amount <= 0:
                continue
            opposite = next(
                (
                    other
                    for (name, c), other in by_change.items()
                    if name == parameter and c.relative == change.relative
                    and c.amount == -change.amount
                ),
                None,
            )  # fmt: skip
            if opposite is None or self.resolution_s <= 0.0:
                continue
            lopsided_s = abs(row.delta_s + opposite.delta_s)
            if lopsided_s > self.resolution_s:
                notes.append(
                    f"{parameter}={opposite.change} and {parameter}={row.change} are lopsided "
                    f"({opposite.delta_s:+.1f} s, {row.delta_s:+.1f} s: {lopsided_s:.1f} s apart "
                    f"from mirror images) beyond the solve's resolution of "
                    f"{self.resolution_s:.1f} s (|dp_time_s − total_time_s| + 0.2 % of the "
                    "finish); read them as a range, not a slope, or ask for the fine preset"
                )
        return notes

    def worth_lines(self, base_values: dict[str, float]) -> list[str]:
        """What one step of each parameter (`WORTH_STEPS`) is worth, in the direction that
        gains time, from the slope through its rows: "−0.01 m² of cda_m2 is worth 38 s here"."""
        lines = []
        for parameter in dict.fromkeys(row.parameter for row in self.rows):
            rows = [row for row in self.rows if row.parameter == parameter]
            points = [(base_values[parameter], self.base_time_s)]
            points += [(row.value, row.total_time_s) for row in rows]
            low, high = min(points), max(points)
            if high[0] == low[0]:
                continue
            slope = (high[1] - low[1]) / (high[0] - low[0])
            step, unit = WORTH_STEPS[parameter]
            sign = "−" if slope > 0 else "+"
            unit_text = f" {unit}" if unit else ""
            worth_s = abs(slope) * step
            shown = f"{worth_s:.0f}" if worth_s >= 10 else f"{worth_s:.1f}"
            lines.append(f"{sign}{step:g}{unit_text} of {parameter} is worth {shown} s here")
        return lines


def base_values(request: SolveRequest) -> dict[str, float]:
    """The value of every what-if key in `request`: the athlete file's, the headwind 0."""
    values = {key: getattr(request.athlete, key) for key in WHAT_IF_KEYS if key != HEADWIND}
    values[HEADWIND] = float(request.conditions.headwind_mps)
    return values


def changed_problem(request: SolveRequest, change: Change) -> tuple[SolveRequest, Any, float]:
    """The request with the athlete changed, the day's conditions and the changed value;
    InputError when the change cannot be made (a key not set, a value out of its range)."""
    conditions = request.conditions
    if change.parameter == HEADWIND:
        if change.relative:
            raise InputError(
                f"what-if {HEADWIND}={change.text}: the headwind is 0 m/s here, so a percentage "
                "changes nothing; give a step in m/s such as +1"
            )
        value = change.applied_to(conditions.headwind_mps)
        return request, dataclasses.replace(conditions, headwind_mps=value), value
    if change.parameter == "air_density_kg_m3" and request.temperature_c is not None:
        raise InputError(
            "what-if air_density_kg_m3: the air density comes from the air temperature given "
            "here (temperature_c); vary it without a temperature"
        )
    current = getattr(request.athlete, change.parameter)
    if current is None:
        raise InputError(
            f"what-if {change.parameter}: the athlete file has no {change.parameter}; set it "
            "first or vary another key"
        )
    value = change.applied_to(float(current))
    document = {**request.athlete.to_dict(), change.parameter: value}
    athlete = parse_athlete(document, source=f"what-if {change.parameter}={change.text}")
    changed = dataclasses.replace(request, athlete=athlete).validate()
    return changed, conditions, value


class ChangeError(InputError):
    """A change that cannot be made; `index` is its place in the list of changes."""

    def __init__(self, message: str, *, index: int) -> None:
        super().__init__(message)
        self.index = index


def check_changes(
    request: SolveRequest, changes: Sequence[str]
) -> list[tuple[Change, tuple[SolveRequest, Any, float]]]:
    """Every change (`KEY=CHANGE`) parsed and made on `request`, before anything is solved:
    each with its changed problem (`changed_problem`). A `ChangeError` (an InputError) names
    the first bad one by its index in `changes`."""
    checked = []
    for index, spec in enumerate(changes):
        try:
            change = parse_change(spec)
            checked.append((change, changed_problem(request, change)))
        except InputError as error:
            raise ChangeError(str(error), index=index) from None
    return checked


def what_if(
    request: SolveRequest,
    changes: Sequence[str] = DEFAULT_CHANGES,
    progress: Callable[[int, int], None] | None = None,
) -> WhatIfTable:
    """The base solve of `request` and one warm-started solve per change (`KEY=CHANGE`, see
    `parse_change`); every change is checked before anything is solved (`check_changes`).

    `progress(done, total)`, when given, is called after the base solve (`done` 0) and after
    each row (`done` the rows solved so far, `total` the number of changes); an exception it
    raises stops the table there."""
    request.validate()
    checked = check_changes(request, changes)
    started = time.perf_counter()
    base, warm = _solve(request, request.conditions, None)
    base_solve_s = time.perf_counter() - started
    if progress is not None:
        progress(0, len(checked))
    rows = []
    for change, (changed, conditions, value) in checked:
        solution, _ = _solve(changed, conditions, warm)
        rows.append(
            WhatIfRow(
                parameter=change.parameter,
                change=change.text,
                value=value,
                total_time_s=solution.total_time_s,
                delta_s=solution.total_time_s - base.total_time_s,
            )
        )
        if progress is not None:
            progress(len(rows), len(checked))
    return WhatIfTable(
        base_time_s=base.total_time_s,
        rows=tuple(rows),
        base_solve_s=base_solve_s,
        table_s=time.perf_counter() - started,
        resolution_s=resolution_s(base),
    )


RESOLUTION_FRACTION = 0.002
"""The `default` preset's stated accuracy, a fraction of the finish (docs/solver.md)."""


def resolution_s(solution: Any) -> float:
    """The resolution of a solve's finish, s: |dp_time_s − total_time_s| (the DP's own estimate
    against the accurate replay) + 0.2 % of the finish. Two solves closer than this are the
    same to the DP."""
    return abs(solution.dp_time_s - solution.total_time_s) + RESOLUTION_FRACTION * abs(
        solution.total_time_s
    )


def _solve(request: SolveRequest, conditions: Any, warm: WarmStart | None) -> tuple[Any, Any]:
    from pacinglab.solver.solve import solve_problem  # the Numba kernels load here

    problem = dataclasses.replace(request.problem, conditions=conditions)
    solution, warm_start = solve_problem(problem, warm_start=warm, **request.solve_settings())
    if not math.isfinite(solution.total_time_s):
        raise InputError("the what-if plan did not finish")
    return solution, warm_start
