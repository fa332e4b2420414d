"""Text tables (CSV) as both the activity and the course readers take them: the bytes as text,
the field separator, and column names with their units ("Speed (km/h)", "elevation_ft")."""

from __future__ import annotations

import re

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
