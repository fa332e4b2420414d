"""Blocks of code copied between the service's modules: 10 or more consecutive lines repeated.

Lines are compared with their indentation stripped; blank lines and comment lines (`#` in
Python, `//` in JavaScript) are left out, so a copy re-indented or commented differently is
still a copy. Each block is printed once, as both places' first and last lines with the block's
fingerprint; the check fails on any block whose fingerprint is not in `ALLOWED`.

    python tools/copies.py            # backend/pacinglab/**/*.py and frontend/js/**/*.js
    python tools/copies.py FILE...    # those files only
"""

from __future__ import annotations

import hashlib
import sys
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = (("backend/pacinglab", "*.py"), ("frontend/js", "*.js"))
MIN_LINES = 10
"""The shortest block counted as a copy (the issue's "10 or more lines")."""

ALLOWED = {
    "2e160c2dc7be": "backward_rk4 and forward_rk4 (solver/dp.py) take the same kernel arguments",
    "88e8f1e06c19": "both DP sweeps (solver/dp.py) call _fill_table with the same 13 arguments",
}
"""Fingerprint → why that copy stays. A copy changed on one side, or grown, is a new copy."""

COMMENT_PREFIXES = {".py": ("#",), ".js": ("//",)}


@dataclass(frozen=True)
class Copy:
    """One block found in two places: each place as (file, first line, last line)."""

    first: tuple[str, int, int]
    second: tuple[str, int, int]
    lines: int
    fingerprint: str

    def __str__(self) -> str:
        (a, a_start, a_end), (b, b_start, b_end) = self.first, self.second
        return (
            f"{a}:{a_start}-{a_end} and {b}:{b_start}-{b_end}: "
            f"{self.lines} lines, fingerprint {self.fingerprint}"
        )


def code_lines(path: Path) -> list[tuple[str, int]]:
    """(stripped text, line number) of each line of `path` that is not blank or a comment."""
    prefixes = COMMENT_PREFIXES.get(path.suffix, ())
    kept = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        text = line.strip()
        if text and not text.startswith(prefixes):
            kept.append((text, number))
    return kept


def find_copies(paths: list[Path], root: Path = ROOT, min_lines: int = MIN_LINES) -> list[Copy]:
    """Every block of `min_lines` or more code lines (`code_lines`) found in two places of
    `paths`, each block at its longest; names are relative to `root` where they are below it."""
    names = [str(p.relative_to(root)) if p.is_relative_to(root) else str(p) for p in paths]
    files = [code_lines(path) for path in paths]
    windows: dict[tuple[str, ...], list[tuple[int, int]]] = defaultdict(list)
    for f, lines in enumerate(files):
        texts = [text for text, _ in lines]
        for i in range(len(texts) - min_lines + 1):
            windows[tuple(texts[i : i + min_lines])].append((f, i))
    copies = []
    for places in windows.values():
        for n, (fa, ia) in enumerate(places):
            for fb, ib in places[n + 1 :]:
                a, b = files[fa], files[fb]
                if ia > 0 and ib > 0 and a[ia - 1][0] == b[ib - 1][0]:
                    continue  # not where the block starts: found from its first line
                if fa == fb and ib - ia < min_lines:
                    continue  # a block overlapping itself (a run of one repeated line)
                length = min_lines
                while (
                    ia + length < len(a)
                    and ib + length < len(b)
                    and a[ia + length][0] == b[ib + length][0]
                    and (fa != fb or ia + length < ib)
                ):
                    length += 1
                block = "\n".join(text for text, _ in a[ia : ia + length])
                copies.append(
                    Copy(
                        first=(names[fa], a[ia][1], a[ia + length - 1][1]),
                        second=(names[fb], b[ib][1], b[ib + length - 1][1]),
                        lines=length,
                        fingerprint=hashlib.sha1(block.encode()).hexdigest()[:12],
                    )
                )
    return sorted(copies, key=lambda copy: (copy.first, copy.second))


def source_files(root: Path = ROOT) -> list[Path]:
    """The service's own Python and JavaScript (`SOURCES`)."""
    return sorted(path for folder, pattern in SOURCES for path in (root / folder).rglob(pattern))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    paths = [Path(arg).resolve() for arg in args] or source_files()
    copies = find_copies(paths)
    new = [copy for copy in copies if copy.fingerprint not in ALLOWED]
    for copy in copies:
        reason = ALLOWED.get(copy.fingerprint)
        print(f"{copy}" + (f" (allowed: {reason})" if reason else ""))
    if new:
        print(
            f"{len(new)} new copied block(s) of {MIN_LINES} or more lines: move the shared code "
            "into one function, or add its fingerprint to ALLOWED in tools/copies.py with why.",
            file=sys.stderr,
        )
        return 1
    print(f"no new copied blocks of {MIN_LINES} or more lines in {len(paths)} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
