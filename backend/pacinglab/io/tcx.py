"""TCX (Garmin Training Center) activities and courses.

Trackpoints are read from `Activities/Activity/Lap/Track` and from `Courses/Course/Track`.
Elements are matched by local name, so any namespace prefix works: Time, Position
(LatitudeDegrees, LongitudeDegrees), AltitudeMeters, DistanceMeters, HeartRateBpm/Value,
Cadence, and the Extensions TPX/Watts and TPX/Speed (m/s).
"""

from __future__ import annotations

from datetime import UTC, datetime
from xml.etree.ElementTree import Element

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries

# local element name -> channel
_CHANNELS = {
    "Watts": "power_w",
    "Value": "heart_rate_bpm",  # only inside HeartRateBpm, see _trackpoint_values
    "Cadence": "cadence_rpm",
    "Speed": "speed_mps",
    "DistanceMeters": "distance_m",
    "LatitudeDegrees": "latitude_deg",
    "LongitudeDegrees": "longitude_deg",
    "AltitudeMeters": "altitude_m",
}


NO_TIMESTAMPS_NOTE = "the file has no timestamps: time_s counts points, one second apart"


def local_name(tag: str) -> str:
    """An XML tag without its '{namespace}' part."""
    return tag.rsplit("}", 1)[-1]


def parse_xml_time(text: str) -> datetime:
    """An ISO 8601 time as written in TCX and GPX ('2019-04-18T14:12:19.000Z'); naive means UTC."""
    moment = datetime.fromisoformat(text.strip())
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=UTC)
    return moment


def read_tcx(root: Element, name: str) -> ActivitySeries:
    """Read the trackpoints of a parsed TCX document (root element TrainingCenterDatabase)."""
    rows = [
        _trackpoint_values(point) for point in root.iter() if local_name(point.tag) == "Trackpoint"
    ]
    if not rows:
        raise InputError(
            f"{name} is a TCX file without trackpoints, so it has no samples to read; "
            "export the recorded activity or course with its track"
        )
    return series_from_points(rows, name, "tcx", [])


def series_from_points(
    rows: list[dict[str, object]], name: str, source_format: str, notes: list[str]
) -> ActivitySeries:
    """Build the series from per-point values ('time' a datetime or absent, channels floats).

    Points without a time are skipped when others have one. A file where no point has a time
    (a route or a course drawn on a map) gets time_s counting points, one second apart, and a
    note saying so: such files are for course import, not for analysis of a ride.
    """
    timed = [row for row in rows if "time" in row]
    if timed:
        if len(timed) < len(rows):
            notes.append(f"skipped {len(rows) - len(timed)} points without a time")
        rows = timed
        times = [row["time"] for row in rows]
        start_time = times[0]
        time_s = np.array([(moment - start_time).total_seconds() for moment in times])
    else:
        notes.append(NO_TIMESTAMPS_NOTE)
        start_time = None
        time_s = np.arange(len(rows), dtype=float)
    channels: dict[str, np.ndarray | None] = {}
    for channel in _CHANNELS.values():
        values = np.array([row.get(channel, np.nan) for row in rows], dtype=float)
        channels[channel] = values if np.isfinite(values).any() else None
    return ActivitySeries(
        time_s=time_s,
        source_format=source_format,
        start_time=start_time,
        repairs=tuple(notes),
        **channels,
    )


def _trackpoint_values(point: Element) -> dict[str, object]:
    """Time and channel values of one Trackpoint; unreadable numbers are left out."""
    row: dict[str, object] = {}
    in_heart_rate = False
    for element in point.iter():
        tag = local_name(element.tag)
        if tag == "HeartRateBpm":
            in_heart_rate = True
            continue
        text = element.text
        if text is None:
            continue
        if tag == "Time":
            try:
                row["time"] = parse_xml_time(text)
            except ValueError:
                continue
        elif tag in _CHANNELS and (tag != "Value" or in_heart_rate):
            try:
                row[_CHANNELS[tag]] = float(text)
            except ValueError:
                continue
    return row
