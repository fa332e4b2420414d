"""What a file is, in words, for the message that refuses it as something else: "it starts with
bytes 8f 3a 11 00", or for JSON, "an athlete file (cp_w, awc_j, …)" or "a GeoJSON course"."""

from __future__ import annotations

import json
from typing import Any

GEOJSON_TYPES = (
    "FeatureCollection",
    "Feature",
    "GeometryCollection",
    "Point",
    "MultiPoint",
    "LineString",
    "MultiLineString",
    "Polygon",
    "MultiPolygon",
)
SOLUTION_FORMAT = "pacinglab.solution"
_ATHLETE_KEYS = ("cp_w", "awc_j")
_SHOWN_KEYS = 4
_LEADING = b"\xef\xbb\xbf \t\r\n"


def describe_start(data: bytes) -> str:
    """'it starts with '<?xml'' for text, 'it starts with bytes 8f 3a 11 00' for binary."""
    text = data.lstrip(_LEADING)[:6]
    if text and all(32 <= byte < 127 for byte in text):
        return f"it starts with '{text.decode('ascii')}'"
    return "it starts with bytes " + " ".join(f"{byte:02x}" for byte in data[:4])


def json_document(data: bytes) -> Any | None:
    """The decoded document when `data` is a whole JSON object or array; None otherwise."""
    if data.lstrip(_LEADING)[:1] not in (b"{", b"["):
        return None
    try:
        return json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None


def json_kind(document: Any) -> str | None:
    """What a JSON document is, when it is one PacingLab knows: its own athlete file, solution
    or plan, or a GeoJSON course; None for any other document."""
    if not isinstance(document, dict):
        return None
    if document.get("format") == SOLUTION_FORMAT:
        return "a PacingLab solution (the result of a solve)"
    if all(key in document for key in _ATHLETE_KEYS):
        return "an athlete file (cp_w, awc_j, …)"
    if "steps" in document and "solve_id" in document:
        return "a PacingLab plan (the steps of a solve)"
    if document.get("type") in GEOJSON_TYPES:
        return "a GeoJSON course"
    return None


def json_top_level(document: Any) -> str:
    """The top level of a JSON document in words: 'an object with keys format, version, …'."""
    if isinstance(document, dict):
        keys = [str(key) for key in document][:_SHOWN_KEYS]
        if not keys:
            return "an empty object"
        more = ", …" if len(document) > _SHOWN_KEYS else ""
        return f"an object with keys {', '.join(keys)}{more}"
    if isinstance(document, list):
        return f"a list of {len(document)} items"
    return f"a single value ({json.dumps(document)[:20]})"
