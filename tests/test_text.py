"""The shared wording and file helpers."""

import pytest

from pacinglab.text import clock_text, count_text, write_atomically


def test_clock_and_counts():
    assert clock_text(3725.4) == "1:02:05"  # 1 h, 2 min, 5.4 s rounded to 5
    assert clock_text(59.6) == "0:01:00"
    assert (count_text(1, "point"), count_text(3, "point")) == ("1 point", "3 points")


def test_write_atomically_replaces_whole_files_and_leaves_nothing_on_failure(tmp_path):
    path = tmp_path / "plan.json"
    write_atomically(path, "old")
    write_atomically(path, b"\x00new")
    assert path.read_bytes() == b"\x00new"

    class Unwritable:
        """Data that fails halfway: str() of it raises inside the write."""

    with pytest.raises(TypeError):
        write_atomically(path, Unwritable())  # type: ignore[arg-type]
    assert path.read_bytes() == b"\x00new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]  # no temporary file
