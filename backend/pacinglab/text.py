"""Small helpers shared by every layer: numbers in words, and files written whole or not at all."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def count_text(number: int, thing: str) -> str:
    """'1 point', '3 points'."""
    return f"{number} {thing}" if number == 1 else f"{number} {thing}s"


def clock_text(seconds: float) -> str:
    """Seconds as h:mm:ss, rounded to the second: 3725.4 → '1:02:05'."""
    whole = round(seconds)
    return f"{whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"


def write_atomically(path: str | Path, data: str | bytes) -> None:
    """Write `data` to a temporary file beside `path`, flush it to disk, then rename it over
    `path`: a reader sees the old file or the new one, never half of one, and a failed write
    leaves no temporary file behind."""
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if isinstance(data, str):
            with os.fdopen(handle, "w", encoding="utf-8", newline="") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
        else:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
