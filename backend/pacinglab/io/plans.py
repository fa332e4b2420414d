"""Pacing plans as CSV: power at the pedals as a function of distance.

A plan file has a header with a distance column (`distance_m`, `start_m`, or `distance_km`) and
a power column (`power_w`, `power` or `watts`); other columns are ignored, so the per-step CSV of
a solve, and the segment CSV of a pacing plan (`start_m`), are themselves plans. Each row starts
a step at its distance; the power holds until the next row's distance, and the last row's power
to the finish.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.text_tables import normalise_line_endings, table_rows
from pacinglab.ranges import range_message

DISTANCE_COLUMNS = {
    "distance_m": 1.0,
    "start_m": 1.0,
    "distance": 1.0,
    "distance_km": 1000.0,
    "km": 1000.0,
}
POWER_COLUMNS = ("power_w", "power", "watts")


def read_power_plan(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a plan file: (start distance of each step, m; power of each step, W)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read it as a CSV text file ({error})") from None
    return parse_power_plan(text, source=str(path))


def parse_power_plan(text: str, *, source: str = "plan") -> tuple[np.ndarray, np.ndarray]:
    """Parse the text of a plan file (see the module docstring); lines may end in LF, CRLF or a
    bare CR."""
    rows = [
        row
        for _, row in table_rows(normalise_line_endings(text), ",", source)
        if any(cell.strip() for cell in row)
    ]
    if not rows:
        raise InputError(f"{source}: the plan is empty; write a header distance_m,power_w")
    header = [cell.strip().lower() for cell in rows[0]]
    distance_index = next((header.index(c) for c in DISTANCE_COLUMNS if c in header), None)
    power_index = next((header.index(c) for c in POWER_COLUMNS if c in header), None)
    if distance_index is None or power_index is None:
        raise InputError(
            f"{source}: the header {','.join(header)!r} needs a distance column (distance_m) "
            "and a power column (power_w)"
        )
    scale = DISTANCE_COLUMNS[header[distance_index]]
    distance_m, power_w = [], []
    for line, row in enumerate(rows[1:], start=2):
        try:
            distance = float(row[distance_index]) * scale
            power = float(row[power_index])
        except (IndexError, ValueError):
            raise InputError(
                f"{source}: line {line} is not two numbers: {','.join(row)!r}"
            ) from None
        if not (math.isfinite(distance) and math.isfinite(power)):
            raise InputError(f"{source}: line {line} holds a value that is not a finite number")
        if not 0.0 <= power <= 2500.0:
            raise InputError(f"{source}: line {line}: {range_message('power_w', power)}")
        distance_m.append(distance)
        power_w.append(power)
    if not distance_m:
        raise InputError(f"{source}: the plan has a header but no steps")
    if distance_m[0] != 0.0:
        raise InputError(
            f"{source}: the first step starts at {distance_m[0]:g} m; it must start at 0 m"
        )
    steps = np.diff(distance_m)
    if np.any(steps <= 0):
        line = int(np.argmax(steps <= 0)) + 3
        raise InputError(f"{source}: line {line}: distances must increase from row to row")
    return np.array(distance_m), np.array(power_w)
