"""Text tables (CSV) as both the activity and the course readers take them: the bytes as text,
its rows one at a time whatever the line endings (LF, CRLF, or the bare CR of old Mac exports,
mixed too), the field separator, and column names with their units ("Speed (km/h)",
"elevation_ft")."""

from __future__ import annotations

import csv
import re
from collections.abc import Iterator

from pacinglab.errors import InputError

MILE_M = 1609.344
"""One international mile, m."""
FOOT_M = 0.3048
"""One international foot, m."""
SEPARATORS = (",", ";", "\t")

_UNIT_SUFFIX = re.compile(r"^(.*?)\s*[\(\[]\s*([^\)\]]*)\s*[\)\]]\s*$")
_SQUEEZE = re.compile(r"[\s_\-]")
_BYTE_ORDER_MARK_AND_SPACE = b"\xef\xbb\xbf \t\r\n"


def looks_like_text_table(data: bytes) -> bool:
    """True when `data` reads as text whose first line (after a byte-order mark and blank
    lines) has a field separator: no NUL byte in its first 4 kB, no control character in that
    line."""
    head = data[:4096]
    if b"\x00" in head:
        return False
    first_line = head.lstrip(_BYTE_ORDER_MARK_AND_SPACE).split(b"\n", 1)[0]
    return (
        bool(first_line)
        and all(byte >= 32 or byte in (9, 13) for byte in first_line)
        and any(separator.encode() in first_line for separator in SEPARATORS)
    )


def decode_text(data: bytes) -> str:
    """CSV bytes as text: UTF-8 (with or without a byte-order mark), else Latin-1."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def normalise_line_endings(text: str) -> str:
    """`text` with every CRLF and bare CR turned into LF."""
    if "\r" not in text:
        return text
    return text.replace("\r\n", "\n").replace("\r", "\n")


def text_lines(text: str) -> Iterator[str]:
    """The lines of LF-ended `text`, each with its LF, made one at a time (a file of a million
    rows never becomes a million strings at once)."""
    start = 0
    size = len(text)
    while start < size:
        end = text.find("\n", start)
        end = size if end < 0 else end + 1
        yield text[start:end]
        start = end


def first_line(text: str) -> str:
    """The first line of LF-ended `text` that is not blank ('' when there is none)."""
    for line in text_lines(text):
        if line.strip():
            return line
    return ""


def table_rows(text: str, delimiter: str, name: str) -> Iterator[tuple[int, list[str]]]:
    """(line number, cells) of each row of LF-ended CSV `text`, one at a time (the number of
    the line where the row ends); a row the csv module cannot split (a field over its size
    limit, say) is refused with InputError naming the file and the line."""
    reader = csv.reader(text_lines(text), delimiter=delimiter)
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as error:
            raise InputError(
                f"{name} is not a readable CSV table at line {reader.line_num} ({error}); "
                "export it again as plain comma-separated text"
            ) from error
        yield reader.line_num, row


def field_separator(header_line: str) -> str:
    """The separator (comma, semicolon or tab) that occurs most often in the header line."""
    return max(SEPARATORS, key=header_line.count)


def split_column_name(column: str) -> tuple[str, str]:
    """('speed', 'km/h') from 'Speed (km/h)': the name and the unit in brackets, each in lower
    case without spaces, underscores or hyphens ('' when there is no unit)."""
    text = column.strip().lower()
    unit = ""
    match = _UNIT_SUFFIX.match(text)
    if match:
        text, unit = match.group(1), match.group(2)
    return _SQUEEZE.sub("", text), _SQUEEZE.sub("", unit)
