"""The copy check of `make check` (tools/copies.py): a block of 10 lines found in two files is a
copy, one of 9 is not."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "tools" / "copies.py"
_spec = importlib.util.spec_from_file_location("copies", SCRIPT)
copies = sys.modules["copies"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(copies)


def _block(lines: int) -> list[str]:
    return [f"total_{n} = total_{n - 1} + step_{n}" for n in range(1, lines + 1)]


def _write(path: Path, before: list[str], block: list[str], after: list[str]) -> Path:
    path.write_text("\n".join([*before, *block, *after]) + "\n")
    return path


def test_a_block_of_ten_lines_in_two_files_is_found_with_both_places(tmp_path: Path):
    # the block starts on line 3 of a.py (after 2 lines of its own) and line 2 of b.py, where
    # it is indented, has a blank line and a comment inside it: neither counts as a line
    block = _block(10)
    a = _write(tmp_path / "a.py", ["import math", "x = 1"], block, ["y = 2"])
    b_block = ["    " + line for line in block[:4]] + ["", "    # same", *block[4:]]
    b = _write(tmp_path / "b.py", ["z = 3"], b_block, [])
    (found,) = copies.find_copies([a, b], root=tmp_path)
    assert found.first == ("a.py", 3, 12)
    assert found.second == ("b.py", 2, 13)
    assert found.lines == 10
    assert str(found).startswith("a.py:3-12 and b.py:2-13: 10 lines, fingerprint ")


def test_a_block_of_nine_lines_is_not_a_copy(tmp_path: Path):
    block = _block(9)
    a = _write(tmp_path / "a.js", ["const a = 1;"], block, ["const b = 2;"])
    b = _write(tmp_path / "b.js", ["const c = 3;"], block, ["const d = 4;"])
    assert copies.find_copies([a, b], root=tmp_path) == []


def test_a_longer_copy_is_reported_once_at_its_full_length(tmp_path: Path):
    block = _block(14)
    a = _write(tmp_path / "a.py", [], block, [])
    b = _write(tmp_path / "b.py", ["w = 0"], block, [])
    (found,) = copies.find_copies([a, b], root=tmp_path)
    assert (found.first, found.second, found.lines) == (("a.py", 1, 14), ("b.py", 2, 15), 14)


def test_the_check_fails_on_a_new_copy_and_passes_on_an_allowed_one(tmp_path: Path, capsys):
    block = _block(10)
    a = _write(tmp_path / "a.py", [], block, [])
    b = _write(tmp_path / "b.py", [], block, [])
    assert copies.main([str(a), str(b)]) == 1
    (found,) = copies.find_copies([a, b], root=tmp_path)
    assert found.fingerprint in capsys.readouterr().out
    copies.ALLOWED[found.fingerprint] = "a test's own copy"
    try:
        assert copies.main([str(a), str(b)]) == 0
    finally:
        del copies.ALLOWED[found.fingerprint]


def test_the_service_has_no_copies_but_the_allowed_ones():
    found = copies.find_copies(copies.source_files())
    assert {copy.fingerprint for copy in found} <= set(copies.ALLOWED)
