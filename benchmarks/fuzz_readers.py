"""A longer fuzz run of the readers than the test suite's (tests/test_fuzz_readers.py).

Seed files: one small file of each format written by the tests' writers (FIT, TCX, GPX, CSV,
GeoJSON), and, where ../shared/data is present, the real files the tests fuzz plus every real
ride (all FIT rides and the 1 MB GPX). Each try takes a
seed file and damages it the ways the tests do: 1 to 4 edits, each overwriting up to 12 bytes,
inserting a short run (random bytes, a bare CR, a NUL, brackets, "1e300", …), deleting up to 64
bytes, or cutting the file off; one try in ten is random bytes under a format's extension.
Every damaged file goes to the reader its extension names (activities and courses), which
must return or raise InputError. Anything else is a crash, printed with its traceback. Also
reported: the slowest file, and the largest peak memory traced while reading one (every 20th
read is traced: tracing makes fitdecode 8 times slower).

Run: .venv/bin/python benchmarks/fuzz_readers.py [--seconds 120] [--seed 0]
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
import traceback
import tracemalloc
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "backend"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from pacinglab.errors import InputError
from pacinglab.io import read_activity_bytes
from pacinglab.io.courses import read_course_bytes

from support.fuzz_seeds import REAL_FILES, generated_files

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
INSERTS = (b"\r", b"\x00", b"[[[[", b"1e300", b"-", b"<x>", b'"', b"\r\n", b"]]}")
SHOWN_CRASHES = 5
TRACE_EVERY = 20
GPX_RIDE = "rides/UrbanBiker2019-04-18_16-12.gpx"


def damage(data: bytes, rng: random.Random) -> bytes:
    """`data` with 1 to 4 random edits (module docstring)."""
    damaged = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        if not damaged:
            break
        at = rng.randrange(len(damaged))
        kind = rng.choice(("overwrite", "insert", "delete", "truncate"))
        if kind == "overwrite":
            for offset in range(rng.randint(1, 12)):
                damaged[(at + offset) % len(damaged)] = rng.randrange(256)
        elif kind == "insert":
            random_run = rng.random() < 0.5
            damaged[at:at] = (
                rng.randbytes(rng.randint(1, 16)) if random_run else rng.choice(INSERTS)
            )
        elif kind == "delete":
            del damaged[at : at + rng.randint(1, 64)]
        else:
            del damaged[at:]
    return bytes(damaged)


def readers(name: str) -> list[tuple[str, object]]:
    """(label, reader) for a file of this name."""
    found: list[tuple[str, object]] = []
    suffix = Path(name).suffix.lower()
    if suffix not in (".geojson", ".json"):
        label = {".fit": "FIT", ".tcx": "TCX", ".gpx": "GPX", ".csv": "CSV"}.get(suffix, "other")
        found.append(
            (f"{label} activity", lambda d, n: read_activity_bytes(d, n, require_power=False))
        )
    label = "GeoJSON" if suffix in (".geojson", ".json") else suffix.lstrip(".").upper() or "other"
    found.append((f"{label} course", read_course_bytes))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="how long to fuzz")
    parser.add_argument("--seed", type=int, default=0, help="the random seed")
    options = parser.parse_args()
    rng = random.Random(options.seed)

    with tempfile.TemporaryDirectory() as folder:
        seeds = generated_files(Path(folder))
    real = [SHARED_DATA / relative for relative in REAL_FILES]
    real += [*sorted((SHARED_DATA / "rides").glob("*.fit")), SHARED_DATA / GPX_RIDE]
    real = list(dict.fromkeys(real))
    seeds.update({path.name: path.read_bytes() for path in real if path.is_file()})
    print(f"{len(seeds)} seed files ({sum(p.is_file() for p in real)} real), seed {options.seed}")

    tried: Counter[str] = Counter()
    refused: Counter[str] = Counter()
    crashes: Counter[str] = Counter()
    shown = 0
    slowest = (0.0, "")
    largest = (0, "")
    names = sorted(seeds)
    deadline = time.monotonic() + options.seconds
    while time.monotonic() < deadline:
        name = rng.choice(names)
        if rng.random() < 0.1:
            data = rng.randbytes(rng.randint(0, 2_000))
        else:
            data = damage(seeds[name], rng)
        for label, read in readers(name):
            tried[label] += 1
            traced = sum(tried.values()) % TRACE_EVERY == 0
            if traced:
                tracemalloc.start()
            started = time.perf_counter()
            try:
                read(data, name)
            except InputError:
                refused[label] += 1
            except Exception:
                crashes[label] += 1
                if shown < SHOWN_CRASHES:
                    shown += 1
                    print(f"crash in {label} on a damaged {name}:\n{traceback.format_exc()}")
            finally:
                seconds = time.perf_counter() - started
                if traced:
                    peak = tracemalloc.get_traced_memory()[1]
                    tracemalloc.stop()
                    largest = max(largest, (peak, f"{label}, {name} ({len(data) / 1e3:.0f} kB)"))
            if not traced:
                slowest = max(slowest, (seconds, f"{label}, {name}"))

    print(f"{'reader':<18} {'files tried':>11} {'refused':>8} {'read':>6} {'crashes':>8}")
    for label in sorted(tried):
        read_count = tried[label] - refused[label] - crashes[label]
        print(
            f"{label:<18} {tried[label]:>11} {refused[label]:>8} {read_count:>6} "
            f"{crashes[label]:>8}"
        )
    print(f"{'all':<18} {sum(tried.values()):>11} {sum(refused.values()):>8} "
          f"{sum(tried.values()) - sum(refused.values()) - sum(crashes.values()):>6} "
          f"{sum(crashes.values()):>8}")  # fmt: skip
    print(f"slowest file {slowest[0]:.2f} s ({slowest[1]}); largest peak memory traced "
          f"{largest[0] / 1e6:.1f} MB ({largest[1]})")  # fmt: skip


if __name__ == "__main__":
    main()
