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

from array import array
from collections.abc import Iterator
from datetime import UTC, datetime

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.fit import FIT_TIMESTAMP_LIMIT, SEMICIRCLE_DEG, fit_start_time
from pacinglab.io.series import ActivitySeries
from pacinglab.io.text_tables import (
    MILE_M,
    field_separator,
    first_line,
    normalise_line_endings,
    split_column_name,
    table_rows,
)

UNIX_SECONDS_MIN = 1e9
UNIX_MILLISECONDS_MIN = 1e11
UNIX_MILLISECONDS_MAX = 1e14
CHUNK_ROWS = 16_384
"""Rows read as Python strings at once; their columns are then turned into NumPy arrays."""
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
    """Read a CSV activity: a FitCSVTool dump, a PeriPedal export or a plain column table.

    Lines may end in LF, CRLF or a bare CR (old Mac exports), mixed too. Rows are read one at a
    time into NumPy arrays of the known channels, so memory grows with the samples kept, not
    with the cells of the file.
    """
    text = normalise_line_endings(text)
    header_line = first_line(text)
    if not header_line:
        raise InputError(f"{name} is an empty CSV file; export the activity again")
    rows = table_rows(text, field_separator(header_line), name)
    header: list[str] = []
    for _, row in rows:
        if any(cell.strip() for cell in row):
            header = [cell.strip() for cell in row]
            break
    if not any(header):
        raise InputError(f"{name} is an empty CSV file; export the activity again")
    if tuple(cell.lower() for cell in header[:3]) == _FITCSV_HEADER:
        return _read_fitcsv(rows, name)
    return _read_table(header, rows, name)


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


def _read_table(
    header: list[str], rows: Iterator[tuple[int, list[str]]], name: str
) -> ActivitySeries:
    """A plain table with a header row; `rows` the (line number, cells) after it."""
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

    time_index, _ = meaning.pop("time_s")
    times = _TimeColumn(name)
    time_parts: list[np.ndarray] = []
    parts: dict[str, list[np.ndarray]] = {channel: [] for channel in meaning}
    malformed_count = 0
    first_malformed = 0  # the line of the first malformed row, 0 while there is none
    last_line = 0
    chunk: list[list[str]] = []
    chunk_lines: list[int] = []

    def take_chunk() -> None:
        nonlocal malformed_count, first_malformed
        if not chunk:
            return
        time_s = times.parse([row[time_index] for row in chunk], chunk_lines)
        readable = np.isfinite(time_s)
        if not readable.all():
            unreadable = np.flatnonzero(~readable)
            malformed_count += unreadable.size
            line = chunk_lines[unreadable[0]]
            first_malformed = min(first_malformed, line) if first_malformed else line
        time_parts.append(time_s[readable])
        for channel, (index, _) in meaning.items():
            parts[channel].append(_numbers([row[index] for row in chunk])[readable])
        chunk.clear()
        chunk_lines.clear()

    columns = len(header)
    for line_number, row in rows:
        if not "".join(row).strip():
            continue
        last_line = line_number
        if len(row) != columns:
            malformed_count += 1
            first_malformed = first_malformed or line_number
            continue
        chunk.append(row)
        chunk_lines.append(line_number)
        if len(chunk) == CHUNK_ROWS:
            take_chunk()
    take_chunk()
    time_s = np.concatenate(time_parts) if time_parts else np.empty(0)
    if not time_s.size:
        raise InputError(
            f"{name} has a header but no row with a readable time; "
            "times must be seconds, hh:mm:ss or ISO date-times"
        )

    channels: dict[str, np.ndarray | None] = dict.fromkeys(_CHANNELS)
    for channel, (_, factor) in meaning.items():
        column = np.concatenate(parts.pop(channel)) * factor
        channels[channel] = column if np.isfinite(column).any() else None
    return ActivitySeries(
        time_s=time_s - time_s[0],
        source_format="csv",
        start_time=times.start_time,
        repairs=tuple(_malformed_note(first_malformed, malformed_count, last_line)),
        **channels,
    )


def _read_fitcsv(rows: Iterator[tuple[int, list[str]]], name: str) -> ActivitySeries:
    """A FitCSVTool dump: `Data` rows of message `record`, fields as (name, value, units)."""
    values = {channel: array("d") for channel in ("time_s", *_CHANNELS)}
    malformed = 0
    for line_number, row in rows:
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
        if "time_s" not in record:
            malformed += 1
            continue
        if not 0 <= record["time_s"] < FIT_TIMESTAMP_LIMIT:
            raise InputError(
                f"{name} has a record timestamp of {record['time_s']:g} at line {line_number}, "
                "which is not a FIT time (whole seconds from 0 to 2^32 - 1); "
                "dump the activity FIT file again"
            )
        for channel, column in values.items():
            column.append(record.get(channel, np.nan))
    if not values["time_s"]:
        raise InputError(
            f"{name} is a FitCSVTool dump without record messages that have a timestamp; "
            "dump the activity FIT file, or export the activity as .fit instead"
        )
    timestamps = np.array(values.pop("time_s"), dtype=float)
    channels: dict[str, np.ndarray | None] = {}
    for channel, column in values.items():
        array_values = np.array(column, dtype=float)
        channels[channel] = array_values if np.isfinite(array_values).any() else None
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


def _malformed_note(first_line: int, count: int, last_line: int) -> list[str]:
    """Plain words for the `count` skipped rows, the first at `first_line`, naming the line
    when it is only one (and saying so when it is the last row, `last_line`)."""
    if not count:
        return []
    if count == 1:
        where = "last row" if first_line == last_line else "row"
        return [f"skipped the malformed {where} (line {first_line})"]
    return [f"skipped {count} malformed rows (first at line {first_line})"]


def _parse_number(text: str) -> float:
    """A float from a cell; NaN when empty or not a number."""
    try:
        return float(text)
    except ValueError:
        return np.nan


def _numbers(cells: list[str]) -> np.ndarray:
    """The cells of one column as floats, NaN where a cell is empty or not a number."""
    try:
        return np.array(cells, dtype=float)
    except ValueError:
        return np.array([_parse_number(cell) for cell in cells], dtype=float)


class _TimeColumn:
    """Reads the time column chunk by chunk: seconds, with NaN where a time is unreadable;
    date-times (ISO or Unix) count from the first one, kept as `start_time`."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.start_time: datetime | None = None

    def parse(self, cells: list[str], lines: list[int]) -> np.ndarray:
        """The seconds of `cells` (the time cells of the rows at `lines`)."""
        try:
            seconds = np.array(cells, dtype=float)
        except ValueError:
            pass
        else:
            if (np.abs(seconds) < UNIX_SECONDS_MIN).all():  # plain seconds (NaN fails this)
                return seconds
        return np.array(
            [self._seconds(cell, line) for cell, line in zip(cells, lines, strict=True)],
            dtype=float,
        )

    def _seconds(self, cell: str, line: int) -> float:
        moment = _parse_time(cell, self.name, line)
        if isinstance(moment, datetime):
            if self.start_time is None:
                self.start_time = moment
            moment = _seconds_between(self.start_time, moment)
        return np.nan if moment is None else moment


def _parse_time(text: str, name: str, line: int) -> float | datetime | None:
    """Seconds from '12.5' or 'hh:mm:ss' / 'mm:ss', a datetime from ISO text or Unix time,
    else None (the row is skipped as malformed).

    Plain numbers from UNIX_SECONDS_MIN (10^9: after 2001-09-09) are Unix times: in seconds
    below UNIX_MILLISECONDS_MIN (10^11, the year 5138 in seconds but 1973 in milliseconds), in
    milliseconds (as JavaScript and many exports write them) from there up to
    UNIX_MILLISECONDS_MAX (10^14 ms, the year 5138). A larger number is no time of a ride: it is
    refused with InputError naming the line.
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
        if seconds < UNIX_SECONDS_MIN:
            return seconds
        if seconds < UNIX_MILLISECONDS_MIN:
            return datetime.fromtimestamp(seconds, UTC)
        if seconds < UNIX_MILLISECONDS_MAX:
            return datetime.fromtimestamp(seconds / 1000.0, UTC)
        raise InputError(
            f"{name} has the time {text} at line {line}, too large for seconds or "
            "milliseconds since 1970; times must be elapsed seconds, hh:mm:ss, ISO date-times "
            "or Unix time in seconds or milliseconds"
        )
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
            return total if np.isfinite(total) else None
    try:
        moment = datetime.fromisoformat(text)
    except ValueError:
        return None
    return moment if moment.tzinfo else moment.replace(tzinfo=UTC)


def _seconds_between(start: datetime, moment: datetime) -> float | None:
    """Seconds from `start` to `moment`; None when the two cannot be compared (an offset that
    takes a date past year 1 or 9999)."""
    try:
        return (moment - start).total_seconds()
    except OverflowError:
        return None
