"""Small helpers shared by every layer: numbers in words, files read with an error a person can
act on, and files written whole or not at all."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from pacinglab.errors import InputError


def count_text(number: int, thing: str) -> str:
    """'1 point', '3 points'."""
    return f"{number} {thing}" if number == 1 else f"{number} {thing}s"


def clock_text(seconds: float) -> str:
    """Seconds as h:mm:ss, rounded to the second: 3725.4 → '1:02:05'."""
    whole = round(seconds)
    return f"{whole // 3600}:{whole % 3600 // 60:02d}:{whole % 60:02d}"


def read_input_bytes(path: Path, *, kind: str, hint: str) -> bytes:
    """The bytes of the file at `path`; an InputError naming the file as given when it is
    missing, a folder (`kind`: what it should have been, e.g. "course file"; `hint`: what to
    do) or unreadable."""
    try:
        return path.read_bytes()
    except FileNotFoundError as error:
        raise InputError(f"{path} does not exist; check the file name and folder") from error
    except IsADirectoryError as error:
        raise InputError(f"{path} is a folder, not {_article(kind)} {kind}; {hint}") from error
    except OSError as error:
        raise InputError(f"{path} cannot be read ({error.strerror}); check its permissions") from (
            error
        )


def _article(noun: str) -> str:
    return "an" if noun[:1] in "aeiou" else "a"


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
