"""GPX 1.0 and 1.1 tracks and routes.

Track points come from every `trk/trkseg/trkpt` (segments joined in file order, with a note),
or, when a file has no track points, from `rte/rtept`. Per point: lat/lon attributes, `ele`,
`time`, and from the extensions (matched by local name, any prefix): power from
`PowerInWatts` (Garmin PowerExtension) or a plain `power` element, `hr`, `cad` and `speed`
(m/s) from Garmin's TrackPointExtension. GPX 1.0 writes `speed` directly in the point.
"""

from __future__ import annotations

import contextlib
from xml.etree.ElementTree import Element

from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries
from pacinglab.io.tcx import local_name, parse_xml_time, series_from_points

_CHANNELS = {
    "PowerInWatts": "power_w",
    "power": "power_w",
    "hr": "heart_rate_bpm",
    "cad": "cadence_rpm",
    "speed": "speed_mps",
    "ele": "altitude_m",
}


def read_gpx(root: Element, name: str) -> ActivitySeries:
    """Read the points of a parsed GPX document (root element gpx)."""
    segments = [element for element in root.iter() if local_name(element.tag) == "trkseg"]
    notes: list[str] = []
    points = [
        point for segment in segments for point in segment if local_name(point.tag) == "trkpt"
    ]
    if points:
        if len(segments) > 1:
            empty = sum(
                1 for segment in segments if not any(local_name(p.tag) == "trkpt" for p in segment)
            )
            detail = f" ({empty} of them empty)" if empty else ""
            notes.append(f"joined {len(segments)} track segments{detail}")
    else:
        points = [element for element in root.iter() if local_name(element.tag) == "rtept"]
    if not points:
        raise InputError(
            f"{name} is a GPX file without track or route points, so it has no samples to read; "
            "export the recorded activity with its track"
        )
    rows = [_point_values(point) for point in points]
    return series_from_points(rows, name, "gpx", notes)


def _point_values(point: Element) -> dict[str, object]:
    """Time, position and channel values of one trkpt or rtept; unreadable numbers are left out."""
    row: dict[str, object] = {}
    for attribute, channel in (("lat", "latitude_deg"), ("lon", "longitude_deg")):
        text = point.get(attribute)
        if text is not None:
            with contextlib.suppress(ValueError):
                row[channel] = float(text)
    for element in point.iter():
        text = element.text
        if text is None or element is point:
            continue
        tag = local_name(element.tag)
        if tag == "time":
            try:
                row["time"] = parse_xml_time(text)
            except ValueError:
                continue
        elif tag in _CHANNELS:
            try:
                row[_CHANNELS[tag]] = float(text)
            except ValueError:
                continue
    return row
