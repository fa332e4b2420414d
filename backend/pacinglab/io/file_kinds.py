"""What a file is, in words, for the message that refuses it as something else: "it starts with
bytes 8f 3a 11 00", or for JSON, "an athlete file (cp_w, awc_j, …)" or "a GeoJSON course"; and
how deep a JSON document nests, measured before it is parsed."""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np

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

MAX_JSON_DEPTH = 100
"""The deepest nesting of arrays and objects a JSON document may have. GeoJSON needs about 10 (a
position in a line of a MultiLineString in a GeometryCollection in a Feature in a
FeatureCollection); Python's parser stops with a RecursionError somewhere near 1,000, and a
document 200,000 levels deep is 400 kB."""
_JSON_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"')
_OPENING, _CLOSING = (0x5B, 0x7B), (0x5D, 0x7D)  # [ {, ] }


def describe_start(data: bytes) -> str:
    """'it starts with '<?xml'' for text, 'it starts with bytes 8f 3a 11 00' for binary."""
    text = data.lstrip(_LEADING)[:6]
    if text and all(32 <= byte < 127 for byte in text):
        return f"it starts with '{text.decode('ascii')}'"
    return "it starts with bytes " + " ".join(f"{byte:02x}" for byte in data[:4])


def json_depth(data: bytes) -> int:
    """How deeply arrays and objects nest in the JSON text `data` (0 for a bare value), counted
    over its brackets outside strings, without parsing it. In UTF-8 no byte of a multi-byte
    character is a bracket or a quote, so the bytes can be scanned as they are."""
    skeleton = np.frombuffer(_JSON_STRING.sub(b"", data), dtype=np.uint8)
    brackets = skeleton[np.isin(skeleton, _OPENING + _CLOSING)]
    if brackets.size == 0:
        return 0
    steps = np.where(np.isin(brackets, _OPENING), 1, -1).astype(np.int64)
    return int(np.cumsum(steps).max())


def json_too_deep(data: bytes) -> int | None:
    """The nesting depth of `data` when it is over MAX_JSON_DEPTH, else None."""
    depth = json_depth(data)
    return depth if depth > MAX_JSON_DEPTH else None


def json_document(data: bytes) -> Any | None:
    """The decoded document when `data` is a whole JSON object or array nested at most
    MAX_JSON_DEPTH deep; None otherwise."""
    if data.lstrip(_LEADING)[:1] not in (b"{", b"["):
        return None
    if json_too_deep(data) is not None:
        return None
    try:
        return json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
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
