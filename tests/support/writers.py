"""Write activity files from arrays, so reader tests make their own fixtures.

Channels are passed by their `ActivitySeries` names: speed_mps, distance_m, cadence_rpm,
heart_rate_bpm, latitude_deg, longitude_deg, altitude_m. NaN means "no value in this sample".

`write_fit` is a minimal FIT encoder written from the FIT protocol description: a 14-byte file
header with its CRC, a file_id message, a record definition and one data message per sample,
and the file CRC. Record fields (number, base type, scale/offset):
timestamp 253 uint32 (seconds since the FIT epoch 1989-12-31T00:00:00Z), position_lat 0 and
position_long 1 sint32 semicircles, altitude 2 uint16 (scale 5, offset 500 m), heart_rate 3
uint8, cadence 4 uint8, distance 5 uint32 (scale 100), speed 6 uint16 (scale 1000), power 7
uint16. A NaN is written as the base type's invalid value (0xFF, 0xFFFF, 0xFFFFFFFF, 0x7FFFFFFF).
"""

from __future__ import annotations

import itertools
import json
import struct
from collections.abc import Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np

FIT_EPOCH = datetime(1989, 12, 31, tzinfo=UTC)
DEFAULT_START = datetime(2024, 7, 6, 10, 0, 0, tzinfo=UTC)

# CRC-16 nibble table of the FIT protocol (polynomial 0xA001, reflected)
_CRC_TABLE = (
    0x0000, 0xCC01, 0xD801, 0x1400, 0xF001, 0x3C00, 0x2800, 0xE401,
    0xA001, 0x6C00, 0x7800, 0xB401, 0x5000, 0x9C01, 0x8801, 0x4400,
)  # fmt: skip

# channel -> (field number, struct code, base type byte, scale, offset, invalid value)
_RECORD_FIELDS = {
    "latitude_deg": (0, "i", 0x85, 2**31 / 180.0, 0.0, 0x7FFFFFFF),
    "longitude_deg": (1, "i", 0x85, 2**31 / 180.0, 0.0, 0x7FFFFFFF),
    "altitude_m": (2, "H", 0x84, 5.0, 500.0, 0xFFFF),
    "heart_rate_bpm": (3, "B", 0x02, 1.0, 0.0, 0xFF),
    "cadence_rpm": (4, "B", 0x02, 1.0, 0.0, 0xFF),
    "distance_m": (5, "I", 0x86, 100.0, 0.0, 0xFFFFFFFF),
    "speed_mps": (6, "H", 0x84, 1000.0, 0.0, 0xFFFF),
    "power_w": (7, "H", 0x84, 1.0, 0.0, 0xFFFF),
}
_TIMESTAMP_FIELD = (253, "I", 0x86)
_CHANNEL_TAGS_TCX = {
    "altitude_m": "AltitudeMeters",
    "distance_m": "DistanceMeters",
    "cadence_rpm": "Cadence",
}


def fit_crc(data: bytes, crc: int = 0) -> int:
    """CRC-16 of the FIT protocol, four bits at a time."""
    for byte in data:
        for nibble in (byte & 0x0F, byte >> 4):
            low = _CRC_TABLE[crc & 0x0F]
            crc = (crc >> 4) & 0x0FFF
            crc = crc ^ low ^ _CRC_TABLE[nibble]
    return crc


def write_fit(
    path: Path,
    time_s: Sequence[float],
    power_w: Sequence[float] | None,
    *,
    start_time: datetime = DEFAULT_START,
    compressed_timestamps: bool = False,
    **channels: Sequence[float],
) -> Path:
    """Write a FIT activity file; time is rounded to whole seconds (FIT timestamps are integers).

    With `compressed_timestamps` each record after the first carries its time in a
    compressed-timestamp record header (5-bit offset from the last full timestamp) instead of a
    timestamp field; a step of 32 s or more falls back to a record with a full timestamp.
    """
    columns = dict(channels)
    if power_w is not None:
        columns["power_w"] = power_w
    unknown = set(columns) - set(_RECORD_FIELDS)
    if unknown:
        raise ValueError(f"unknown channels {sorted(unknown)}")
    order = [channel for channel in _RECORD_FIELDS if channel in columns]
    values = {channel: np.asarray(columns[channel], dtype=float) for channel in order}
    start_s = round((start_time - FIT_EPOCH).total_seconds())
    timestamps = [start_s + round(t) for t in time_s]

    body = bytearray()
    # file_id (global 0) in local message 0: type=4 (activity), manufacturer=255 (development)
    body += _definition(0, 0, [(0, 1, 0x00), (1, 2, 0x84), (4, 4, 0x86)])
    body += bytes([0x00]) + struct.pack("<BHI", 4, 255, timestamps[0] if timestamps else start_s)
    sample_fields = []
    for channel in order:
        number, code, base_type = _RECORD_FIELDS[channel][:3]
        sample_fields.append((number, struct.calcsize(code), base_type))
    number, code, base_type = _TIMESTAMP_FIELD
    body += _definition(1, 20, [(number, struct.calcsize(code), base_type), *sample_fields])
    if compressed_timestamps:
        body += _definition(2, 20, sample_fields)  # local 2: a record timed by its header
    fmt = "<" + "".join(_RECORD_FIELDS[channel][1] for channel in order)
    latest = None  # a compressed header counts from the latest timestamp, full or compressed
    for index, timestamp in enumerate(timestamps):
        samples = struct.pack(fmt, *(_encode(c, values[c][index]) for c in order))
        if compressed_timestamps and latest is not None and 0 <= timestamp - latest < 32:
            body += bytes([0x80 | (2 << 5) | (timestamp & 0x1F)]) + samples
        else:
            body += bytes([0x01]) + struct.pack("<I", timestamp) + samples
        latest = timestamp

    header = struct.pack("<BBHI4s", 14, 0x20, 2132, len(body), b".FIT")
    header += struct.pack("<H", fit_crc(header))
    content = header + bytes(body)
    path.write_bytes(content + struct.pack("<H", fit_crc(content)))
    return path


def _definition(local: int, global_number: int, fields: list[tuple[int, int, int]]) -> bytes:
    """A definition message: local type, little-endian, global message number, field list."""
    out = bytes([0x40 | local, 0, 0]) + struct.pack("<HB", global_number, len(fields))
    return out + b"".join(bytes(field) for field in fields)


def _encode(channel: str, value: float) -> int:
    """Scaled integer of one sample, or the base type's invalid value for NaN."""
    _, _, _, scale, offset, invalid = _RECORD_FIELDS[channel]
    if not np.isfinite(value):
        return invalid
    return round((value + offset) * scale)


def write_csv(
    path: Path,
    time_s: Sequence[float],
    power_w: Sequence[float] | None,
    **channels: Sequence[float],
) -> Path:
    """Write a CSV with a header of the channel names (time_s, power_w, heart_rate_bpm, …)."""
    columns = {"time_s": time_s}
    if power_w is not None:
        columns["power_w"] = power_w
    columns.update(channels)
    arrays = [np.asarray(values, dtype=float) for values in columns.values()]
    lines = [",".join(columns)]
    for row in zip(*arrays, strict=True):
        lines.append(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_tcx(
    path: Path,
    time_s: Sequence[float],
    power_w: Sequence[float] | None,
    *,
    start_time: datetime = DEFAULT_START,
    course: bool = False,
    **channels: Sequence[float],
) -> Path:
    """Write a TCX activity (or, with `course`, a course) with one lap and one track."""
    points = []
    for index, moment in enumerate(_moments(start_time, time_s)):
        parts = [f"<Time>{moment}</Time>"]
        lat, lon = _value(channels, "latitude_deg", index), _value(channels, "longitude_deg", index)
        if lat is not None and lon is not None:
            parts.append(
                f"<Position><LatitudeDegrees>{lat!r}</LatitudeDegrees>"
                f"<LongitudeDegrees>{lon!r}</LongitudeDegrees></Position>"
            )
        for channel, tag in _CHANNEL_TAGS_TCX.items():
            value = _value(channels, channel, index)
            if value is not None and channel != "cadence_rpm":
                parts.append(f"<{tag}>{value!r}</{tag}>")
        heart_rate = _value(channels, "heart_rate_bpm", index)
        if heart_rate is not None:
            parts.append(f"<HeartRateBpm><Value>{heart_rate:.0f}</Value></HeartRateBpm>")
        cadence = _value(channels, "cadence_rpm", index)
        if cadence is not None:
            parts.append(f"<Cadence>{cadence:.0f}</Cadence>")
        extension = []
        speed = _value(channels, "speed_mps", index)
        if speed is not None:
            extension.append(f"<ns3:Speed>{speed!r}</ns3:Speed>")
        power = None if power_w is None else float(power_w[index])
        if power is not None and np.isfinite(power):
            extension.append(f"<ns3:Watts>{power:.0f}</ns3:Watts>")
        if extension:
            parts.append(f"<Extensions><ns3:TPX>{''.join(extension)}</ns3:TPX></Extensions>")
        points.append(f"<Trackpoint>{''.join(parts)}</Trackpoint>")
    track = f"<Track>{''.join(points)}</Track>"
    first = _moments(start_time, time_s[:1])[0] if len(time_s) else ""
    if course:
        body = f"<Courses><Course><Name>test</Name>{track}</Course></Courses>"
    else:
        body = (
            f'<Activities><Activity Sport="Biking"><Id>{first}</Id>'
            f'<Lap StartTime="{first}">{track}</Lap></Activity></Activities>'
        )
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<TrainingCenterDatabase xmlns="http://www.garmin.com/xmlschemas/TrainingCenterDatabase/v2"'
        ' xmlns:ns3="http://www.garmin.com/xmlschemas/ActivityExtension/v2">'
        f"{body}</TrainingCenterDatabase>\n"
    )
    return path


def write_gpx(
    path: Path,
    time_s: Sequence[float] | None,
    power_w: Sequence[float] | None,
    *,
    start_time: datetime = DEFAULT_START,
    segment_starts: Sequence[int] = (),
    route: bool = False,
    plain_power: bool = False,
    **channels: Sequence[float],
) -> Path:
    """Write a GPX 1.1 track (or, with `route`, a route) with points at lat/lon per sample.

    `segment_starts` lists the indices at which a new trkseg begins. Power goes into
    `gpxpx:PowerInWatts`, or into a plain `power` element with `plain_power`; hr and cad into
    `gpxtpx:TrackPointExtension`. `time_s` None writes points without time.
    """
    count = len(channels["latitude_deg"])
    moments = _moments(start_time, time_s) if time_s is not None else [None] * count
    tag = "rtept" if route else "trkpt"
    points = []
    for index, moment in enumerate(moments):
        parts = []
        altitude = _value(channels, "altitude_m", index)
        if altitude is not None:
            parts.append(f"<ele>{altitude!r}</ele>")
        if moment is not None:
            parts.append(f"<time>{moment}</time>")
        extension = []
        track_point = []
        for channel, name in (("heart_rate_bpm", "hr"), ("cadence_rpm", "cad")):
            value = _value(channels, channel, index)
            if value is not None:
                track_point.append(f"<gpxtpx:{name}>{value:.0f}</gpxtpx:{name}>")
        if track_point:
            extension.append(
                f"<gpxtpx:TrackPointExtension>{''.join(track_point)}</gpxtpx:TrackPointExtension>"
            )
        power = None if power_w is None else float(power_w[index])
        if power is not None and np.isfinite(power):
            element = "power" if plain_power else "gpxpx:PowerInWatts"
            extension.append(f"<{element}>{power:.0f}</{element}>")
        if extension:
            parts.append(f"<extensions>{''.join(extension)}</extensions>")
        lat, lon = float(channels["latitude_deg"][index]), float(channels["longitude_deg"][index])
        points.append(f'<{tag} lat="{lat!r}" lon="{lon!r}">{"".join(parts)}</{tag}>')
    if route:
        body = f"<rte>{''.join(points)}</rte>"
    else:
        bounds = [0, *segment_starts, len(points)]
        segments = [
            f"<trkseg>{''.join(points[a:b])}</trkseg>" for a, b in itertools.pairwise(bounds)
        ]
        body = f"<trk>{''.join(segments)}</trk>"
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<gpx version="1.1" creator="tests" xmlns="http://www.topografix.com/GPX/1/1"'
        ' xmlns:gpxtpx="http://www.garmin.com/xmlschemas/TrackPointExtension/v2"'
        ' xmlns:gpxpx="http://www.garmin.com/xmlschemas/PowerExtensionv1.xsd">'
        f"{body}</gpx>\n"
    )
    return path


def _moments(start_time: datetime, time_s: Sequence[float]) -> list[str]:
    """ISO 8601 UTC times with milliseconds, 'Z' suffixed."""
    return [
        (start_time + timedelta(seconds=float(t))).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"
        for t in time_s
    ]


def _value(channels: dict[str, Sequence[float]], channel: str, index: int) -> float | None:
    """One finite sample of a channel, or None when absent or NaN."""
    if channel not in channels:
        return None
    value = float(channels[channel][index])
    return value if np.isfinite(value) else None


def write_fit_course(path: Path, time_s: Sequence[float], **channels: Sequence[float]) -> Path:
    """Write a FIT course file: `write_fit` with the file_id type set to 6 (course).

    The file_id type byte sits at offset 30: after the 14-byte header, the 15-byte file_id
    definition (6 bytes plus 3 fields of 3 bytes) and the data message's 1-byte record header.
    The file CRC is computed again over the changed content.
    """
    write_fit(path, time_s, None, **channels)
    content = bytearray(path.read_bytes()[:-2])
    content[30] = 6
    path.write_bytes(bytes(content) + struct.pack("<H", fit_crc(bytes(content))))
    return path


def write_geojson(
    path: Path,
    lines: Sequence[Sequence[Sequence[float]]],
    *,
    wrap: str = "collection",
    multi: bool = True,
) -> Path:
    """Write lines of [lon, lat(, ele)] positions as GeoJSON.

    `multi` writes one MultiLineString (else each line is a LineString, one per feature);
    `wrap` is "collection" (a FeatureCollection), "feature" (one Feature, `multi` or a single
    line) or "geometry" (the bare geometry).
    """
    as_lists = [[[float(v) for v in position] for position in line] for line in lines]
    if multi:
        geometries = [{"type": "MultiLineString", "coordinates": as_lists}]
    else:
        geometries = [{"type": "LineString", "coordinates": line} for line in as_lists]
    features = [{"type": "Feature", "properties": {}, "geometry": g} for g in geometries]
    if wrap == "collection":
        document: object = {"type": "FeatureCollection", "features": features}
    elif wrap == "feature":
        document = features[0]
    else:
        document = geometries[0]
    path.write_text(json.dumps(document))
    return path


def write_course_csv(path: Path, **columns: Sequence[float]) -> Path:
    """Write a CSV with a header of the column names as given; NaN is an empty cell."""
    arrays = [np.asarray(values, dtype=float) for values in columns.values()]
    lines = [",".join(columns)]
    for row in zip(*arrays, strict=True):
        lines.append(",".join("" if not np.isfinite(v) else repr(float(v)) for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path
