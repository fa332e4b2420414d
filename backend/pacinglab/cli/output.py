"""What the commands print: exit codes, JSON documents, numbers and warnings."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


def jsonable(value: Any) -> Any:
    """Plain JSON types: numpy arrays and scalars become lists and numbers, NaN becomes null."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def print_json(document: Any) -> None:
    print(json.dumps(jsonable(document), indent=2, allow_nan=False))


def fmt(value: float | None, spec: str = ".1f", unit: str = "") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:{spec}}{unit}"


def print_lines(lines: Sequence[str], label: str = "") -> None:
    """Each line indented by two spaces under the heading just printed, after `label`."""
    for line in lines:
        print(f"  {label}{line}")


def print_warnings(warnings: Sequence[str]) -> None:
    print_lines(warnings, "warning: ")
