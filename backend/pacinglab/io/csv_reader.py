"""CSV activity files: plain column tables, PeriPedal exports and Garmin FitCSVTool dumps.

Plain tables: the first row names the columns; names are matched ignoring case, spaces,
underscores and hyphens, with an optional unit in brackets ("Speed (km/h)"). The time column
holds seconds ("12.5"), clock time ("01:02:03", "02:03") or ISO date-times. A table without a
time column is refused rather than assumed to be 1 Hz: a guessed rate would silently stretch or
squeeze every duration the analyses compute, and pauses would vanish.

Rows with a different number of fields than the header, or without a readable time, are skipped
and counted; an empty or non-numeric cell is a missing sample (NaN).
"""

from __future__ import annotations

import csv
import io
from datetime import UTC, datetime

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.fit import SEMICIRCLE_DEG, fit_start_time
from pacinglab.io.series import ActivitySeries
from pacinglab.io.text_tables import MILE_M, field_separator, split_column_name

KPH_TO_MPS = 1000.0 / 3600.0
MPH_TO_MPS = 0.44704

# normalised column name -> (channel, factor to SI units)
_COLUMNS: dict[str, tuple[str, float]] = {}
for _names, _channel, _factor in (
    (
        "time secs sec seconds times elapsed elapseds elapsedtime elapsedtimes timestamp hh:mm:ss",
        "time_s",
        1.0,
    ),
    ("power watts watt powerw pwr", "power_w", 1.0),
    ("hr heartrate heartratebpm hrbpm bpm", "heart_rate_bpm", 1.0),
    ("cadence cad rpm cadencerpm", "cadence_rpm", 1.0),
    ("speed speedmps speedm/s mps m/s", "speed_mps", 1.0),
    ("kph speedkph km/h kmh speedkm/h speedkmh", "speed_mps", KPH_TO_MPS),
    ("mph speedmph", "speed_mps", MPH_TO_MPS),
    ("distance distancem dist distm meters", "distance_m", 1.0),
    ("km distancekm distkm", "distance_m", 1000.0),
    ("miles distancemi distancemiles", "distance_m", MILE_M),
    ("lat latitude latdeg latitudedeg", "latitude_deg", 1.0),
    ("lon lng long longitude londeg longitudedeg", "longitude_deg", 1.0),
    ("alt altitude ele elevation altm altitudem elevationm elem", "altitude_m", 1.0),
):
    for _name in _names.split():
        _COLUMNS[_name] = (_channel, _factor)

_CHANNELS = (
    "power_w",
    "heart_rate_bpm",
    "cadence_rpm",
    "speed_mps",
    "distance_m",
    "latitude_deg",
    "longitude_deg",
    "altitude_m",
)
_FITCSV_HEADER = ("type", "local number", "message")
_FITCSV_FIELDS = {
    "timestamp": "time_s",
    "power": "power_w",
    "heart_rate": "heart_rate_bpm",
    "cadence": "cadence_rpm",
    "enhanced_speed": "speed_mps",
    "speed": "speed_mps",
    "distance": "distance_m",
    "position_lat": "latitude_deg",
    "position_long": "longitude_deg",
    "enhanced_altitude": "altitude_m",
    "altitude": "altitude_m",
}
_SPEED_UNITS = {
    "m/s": 1.0,
    "km/h": KPH_TO_MPS,
    "kph": KPH_TO_MPS,
    "kmh": KPH_TO_MPS,
    "mph": MPH_TO_MPS,
}
_DISTANCE_UNITS = {"m": 1.0, "km": 1000.0, "mi": MILE_M, "miles": MILE_M}


def read_csv(text: str, name: str) -> ActivitySeries:
    """Read a CSV activity: a FitCSVTool dump, a PeriPedal export or a plain column table."""
    lines = text.splitlines()
    dialect_delimiter = field_separator(lines[0])
    rows = list(csv.reader(io.StringIO(text), delimiter=dialect_delimiter))
    if not any(any(cell.strip() for cell in row) for row in rows):
        raise InputError(f"{name} is an empty CSV file; export the activity again")
    header = [cell.strip() for cell in rows[0]]
    if tuple(cell.lower() for cell in header[:3]) == _FITCSV_HEADER:
        return _read_fitcsv(rows[1:], name)
    return _read_table(header, rows[1:], name)


def _column_meaning(column: str, peripedal: bool) -> tuple[str, float] | None:
    """The channel and unit factor of one header cell, or None when it is not known."""
    base, unit = split_column_name(column)
    if peripedal and base == "speed":
        # PeriPedal's Speed is in mph: its Power column equals 5.31 v + 0.0190 v^3 with v in
        # this unit (least-squares fit over the step test, rms error 5 W), which is the Kurt
        # Kinetic fluid-trainer curve in mph (5.24 v + 0.0192 v^3); in km/h the 130-330 W
        # steps would be ridden at 15-22 km/h, in m/s at 54-80 km/h.
        return "speed_mps", MPH_TO_MPS
    if unit and (base + unit) in _COLUMNS:
        return _COLUMNS[base + unit]
    if base in _COLUMNS:
        channel, factor = _COLUMNS[base]
        if unit and channel == "speed_mps":
            factor = _SPEED_UNITS.get(unit, factor)
        elif unit and channel == "distance_m":
            factor = _DISTANCE_UNITS.get(unit, factor)
        return channel, factor
    return None


def _read_table(header: list[str], rows: list[list[str]], name: str) -> ActivitySeries:
    """A plain table with a header row."""
    peripedal = bool(header) and split_column_name(header[0])[0] == "mmdd"
    meaning: dict[str, tuple[int, float]] = {}
    for index, column in enumerate(header):
        found = _column_meaning(column, peripedal)
        if found is not None and found[0] not in meaning:
            meaning[found[0]] = (index, found[1])
    shown = ", ".join(header[:12]) + (", …" if len(header) > 12 else "")
    if not meaning:
        raise InputError(
            f"{name} has no column this reader knows (columns: {shown}); "
            "name them for example time, power, heart_rate, cadence, speed, distance"
        )
    if "time_s" not in meaning:
        raise InputError(
            f"{name} has no time column (columns: {shown}); add one named time, seconds, "
            "elapsed or timestamp holding seconds or hh:mm:ss"
        )

    time_index, _ = meaning["time_s"]
    times: list[float] = []
    kept: list[list[str]] = []
    malformed_lines: list[int] = []
    start_time = None
    for line_number, row in enumerate(rows, start=2):
        if not any(cell.strip() for cell in row):
            continue
        moment = _parse_time(row[time_index]) if len(row) == len(header) else None
        if moment is None:
            malformed_lines.append(line_number)
            continue
        if isinstance(moment, datetime):
            if start_time is None:
                start_time = moment
            moment = (moment - start_time).total_seconds()
        times.append(moment)
        kept.append(row)
    if not kept:
        raise InputError(
            f"{name} has a header but no row with a readable time; "
            "times must be seconds, hh:mm:ss or ISO date-times"
        )

    channels: dict[str, np.ndarray | None] = dict.fromkeys(_CHANNELS)
    for channel, (index, factor) in meaning.items():
        if channel == "time_s":
            continue
        values = np.array([_parse_number(row[index]) for row in kept]) * factor
        channels[channel] = values if np.isfinite(values).any() else None
    time_s = np.array(times, dtype=float)
    return ActivitySeries(
        time_s=time_s - time_s[0],
        source_format="csv",
        start_time=start_time,
        repairs=tuple(_malformed_note(malformed_lines, len(rows) + 1)),
        **channels,
    )


def _read_fitcsv(rows: list[list[str]], name: str) -> ActivitySeries:
    """A FitCSVTool dump: `Data` rows of message `record`, fields as (name, value, units)."""
    records: list[dict[str, float]] = []
    malformed = 0
    for row in rows:
        if len(row) < 3 or row[0].strip() != "Data" or row[2].strip() != "record":
            continue
        record: dict[str, float] = {}
        for position in range(3, len(row) - 1, 3):
            channel = _FITCSV_FIELDS.get(row[position].strip())
            if channel is None or channel in record:
                continue
            value = _parse_number(row[position + 1])
            if np.isfinite(value):
                record[channel] = value
        if "time_s" in record:
            records.append(record)
        else:
            malformed += 1
    if not records:
        raise InputError(
            f"{name} is a FitCSVTool dump without record messages that have a timestamp; "
            "dump the activity FIT file, or export the activity as .fit instead"
        )
    timestamps = np.array([record["time_s"] for record in records])
    channels: dict[str, np.ndarray | None] = {}
    for channel in _CHANNELS:
        values = np.array([record.get(channel, np.nan) for record in records])
        channels[channel] = values if np.isfinite(values).any() else None
    for channel in ("latitude_deg", "longitude_deg"):
        if channels[channel] is not None:
            channels[channel] = channels[channel] * SEMICIRCLE_DEG
    first = timestamps[0]
    start_time, note = fit_start_time(first)
    notes = [f"skipped {malformed} record rows without a timestamp"] if malformed else []
    if note:
        notes.append(note)
    return ActivitySeries(
        time_s=timestamps - first,
        source_format="csv",
        start_time=start_time,
        repairs=tuple(notes),
        **channels,
    )


def _malformed_note(lines: list[int], last_line: int) -> list[str]:
    """Plain words for the skipped rows, naming the line when it is only one."""
    if not lines:
        return []
    if len(lines) == 1:
        where = "last row" if lines[0] == last_line else "row"
        return [f"skipped the malformed {where} (line {lines[0]})"]
    return [f"skipped {len(lines)} malformed rows (first at line {lines[0]})"]


def _parse_number(text: str) -> float:
    """A float from a cell; NaN when empty or not a number."""
    try:
        return float(text)
    except ValueError:
        return np.nan


def _parse_time(text: str) -> float | datetime | None:
    """Seconds from '12.5' or 'hh:mm:ss' / 'mm:ss', a datetime from ISO text, else None.

    Plain numbers of 10^9 or more are Unix timestamps (seconds since 1970, after 2001-09-09).
    """
    text = text.strip()
    if not text:
        return None
    try:
        seconds = float(text)
    except ValueError:
        pass
    else:
        if not np.isfinite(seconds):
            return None
        return datetime.fromtimestamp(seconds, UTC) if seconds >= 1e9 else seconds
    parts = text.split(":")
    if 2 <= len(parts) <= 3 and all(parts):
        try:
            numbers = [float(part) for part in parts]
        except ValueError:
            numbers = None
        if numbers is not None:
            total = 0.0
            for number in numbers:
                total = total * 60.0 + number
            return total
    try:
        moment = datetime.fromisoformat(text)
    except ValueError:
        return None
    return moment if moment.tzinfo else moment.replace(tzinfo=UTC)
