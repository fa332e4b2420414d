"""The checks every upload goes through: its size limit and the name it is stored under."""

from __future__ import annotations

import pytest

from pacinglab.errors import InputError, UploadTooLarge
from pacinglab.upload_checks import MAX_FILENAME_CHARS, check_upload_size, clean_filename


@pytest.mark.parametrize(
    ("given", "kept"),
    [
        ("ride.fit", "ride.fit"),
        ("C:\\Users\\coach\\Desktop\\3mt.fit", "3mt.fit"),  # a Windows browser's full path
        ("/home/coach/stage 4.gpx", "stage 4.gpx"),
        ("folder/", "upload"),
        ("", "upload"),
        (None, "upload"),
    ],
)
def test_the_stored_name_has_no_folder(given: str | None, kept: str) -> None:
    assert clean_filename(given, "upload") == kept


def test_a_long_name_keeps_its_end_where_the_extension_is() -> None:
    name = clean_filename("x" * 300 + ".fit", "upload")
    assert len(name) == MAX_FILENAME_CHARS
    assert name.endswith("xx.fit")


def test_the_limit_is_inclusive_and_names_the_file() -> None:
    check_upload_size(200_000, 200_000, "big.fit")
    check_upload_size(10**9, None, "big.fit")
    with pytest.raises(UploadTooLarge, match=r"big\.fit is over the limit of 0\.2 MB") as raised:
        check_upload_size(200_001, 200_000, "big.fit")
    assert isinstance(raised.value, InputError)


@pytest.mark.parametrize(
    ("given", "kept"),
    [
        ("\u202ecsv.exe", "csv.exe"),  # shown as "exe.vsc" with the override
        ("ride\u202egpx.exe", "ridegpx.exe"),
        ("C:\\Users\\\u2067coach\u2069\\3mt\u200f.fit", "3mt.fit"),
        ("stage\t4\n.gpx", "stage 4 .gpx"),
        ("\u202e\u200b\x00", "upload"),  # nothing visible: the default
    ],
)
def test_the_stored_name_has_no_invisible_characters(given: str, kept: str) -> None:
    assert clean_filename(given, "upload") == kept


def test_a_long_name_cut_to_its_end_starts_with_no_lone_joiner() -> None:
    # 256 characters: the last MAX_FILENAME_CHARS (255) start at the joiner, which goes
    name = clean_filename("👩\u200d💻" + "x" * 249 + ".fit", "upload")
    assert name == "💻" + "x" * 249 + ".fit"
