"""Read any supported activity file into an `ActivitySeries`, and repair what can be repaired.

The format comes from the file name's extension (.fit, .tcx, .gpx, .csv, any case), and the
content must agree with it: a FIT file starts with a header whose size byte is 12 or 14 and whose
bytes 8..11 are '.FIT'; TCX and GPX are XML with root element TrainingCenterDatabase or gpx;
CSV is text with a field separator in its first line. Without a known extension the content
decides. XML is parsed only through defusedxml, which refuses entity declarations and external
references.

Repairs, each reported in `ActivitySeries.repairs` with its count:

- Records whose time equals (duplicate) or precedes (backwards) the latest time seen so far are
  dropped; the first one of each time is kept.
- Power samples set to missing (NaN, never 0, so later code can tell a dropout from coasting):
  negative values; values above `POWER_CAP_W` = 3000 W, above the highest peak power measured
  in elite track sprinters (about 2,500 W over 1 s); and isolated spikes, samples more than
  `SPIKE_MARGIN_W` = 1000 W above the median of the `SPIKE_WINDOW` = 5 samples centred on them
  (missing samples left out of the median). Within five samples, one or two spike samples cannot
  move the median, while a real effort of three samples or more is the median itself: a 1 Hz
  sprint of 3 s or longer is never touched, however hard.
- Pauses: gaps of more than `PAUSE_S` = 5 s between records are counted and reported with
  their total and longest length; the samples are left as they are.

A recording that spans more than `MAX_RECORDING_S` (30 days) is refused, and so is XML nested
more than `MAX_XML_DEPTH` (100) elements deep. Any failure of a
reader or its library on a damaged file (fitdecode raising `ValueError: size`, say) is answered
as InputError naming the file, like every other refusal.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path, PurePath
from xml.etree.ElementTree import Element, ParseError

import defusedxml
import defusedxml.ElementTree
import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from pacinglab.errors import InputError
from pacinglab.io.csv_reader import read_csv
from pacinglab.io.file_kinds import describe_start, json_document, json_kind, json_top_level
from pacinglab.io.fit import looks_like_fit, read_fit
from pacinglab.io.gpx import read_gpx
from pacinglab.io.series import PAUSE_S, ActivitySeries
from pacinglab.io.tcx import NO_TIMESTAMPS_NOTE, local_name, read_tcx
from pacinglab.io.text_tables import decode_text, looks_like_text_table
from pacinglab.text import count_text, read_input_bytes

logger = logging.getLogger(__name__)

POWER_CAP_W = 3000.0
SPIKE_MARGIN_W = 1000.0
SPIKE_WINDOW = 5
MAX_XML_DEPTH = 100
"""The deepest nesting of XML elements a TCX or GPX file may have. A TCX watt reading is 9
levels down (TrainingCenterDatabase, Activities, Activity, Lap, Track, Trackpoint, Extensions,
TPX, Watts); 100,000 Trackpoints nested in each other took the TCX reader, which reads each
one's descendants, minutes (quadratic time)."""
MAX_RECORDING_S = 30 * 86400.0
"""The longest span a recording may have from its first record to its last (30 days, a stage
race ridden as one file): a longer one has a damaged timestamp, and its 1 Hz power
(`power_1hz`) would take memory in proportion."""

EXPORT_HINT = "export the activity as .fit, .tcx, .gpx or .csv"
_EXTENSIONS = {".fit": "fit", ".tcx": "tcx", ".gpx": "gpx", ".csv": "csv"}
_FORMAT_NAMES = {"fit": "FIT", "tcx": "TCX", "gpx": "GPX", "csv": "CSV"}
_XML_ROOTS = {"TrainingCenterDatabase": "tcx", "gpx": "gpx"}
_CHANNELS = (
    "power_w",
    "speed_mps",
    "distance_m",
    "cadence_rpm",
    "heart_rate_bpm",
    "latitude_deg",
    "longitude_deg",
    "altitude_m",
)


def read_activity(path: str | Path, *, require_power: bool = True) -> ActivitySeries:
    """Read a .fit, .tcx, .gpx or .csv activity file from disk; see `read_activity_bytes`.

    Error messages name the file by `path` as given.
    """
    path = Path(path)
    data = read_input_bytes(path, kind="activity file", hint=EXPORT_HINT)
    return _read(data, str(path), path.suffix, require_power)


def read_activity_bytes(
    data: bytes, filename: str, *, require_power: bool = True
) -> ActivitySeries:
    """Read an activity from its bytes; `filename` gives the format and names it in errors.

    Returns samples in strictly increasing time from 0.0, repaired as the module docstring
    describes. Raises InputError when the content is not the named format, is empty, truncated
    or damaged, or (with `require_power`) carries no power values. With `require_power=False`
    a file without power (a GPX course, say) reads with `power_w` None. Error messages name
    the file by the last part of `filename` (an upload's client-side folders are left out).
    """
    name = PurePath(filename).name or filename
    return _read(data, name, PurePath(name).suffix, require_power)


def _read(data: bytes, name: str, suffix: str, require_power: bool) -> ActivitySeries:
    """Check the content against the extension, read, repair, and check for power.

    Whatever a reader or its library raises on a damaged file becomes an InputError naming the
    file (and is logged with its traceback): a reader never fails any other way.
    """
    try:
        series = repair_series(_read_series(data, name, suffix))
    except (InputError, MemoryError):
        raise
    except Exception as error:
        logger.warning("reading %s failed", name, exc_info=error)
        raise InputError(
            f"{name} could not be read ({type(error).__name__}: {str(error)[:80]}); the file "
            f"is damaged or is not what its name says: {EXPORT_HINT}"
        ) from error
    if not series.duration_s <= MAX_RECORDING_S:  # NaN and infinity too
        days = series.duration_s / 86400
        raise InputError(
            f"{name} spans {f'{days:.0f}' if days < 1e6 else f'{days:.1e}'} days from its first "
            f"record to its last, more than the {MAX_RECORDING_S / 86400:.0f} days of any ride: "
            f"a timestamp is damaged; {EXPORT_HINT}"
        )
    if require_power and (series.power_w is None or not np.isfinite(series.power_w).any()):
        raise InputError(_no_power_text(name, series))
    return series


def _read_series(data: bytes, name: str, suffix: str) -> ActivitySeries:
    """The series of the format the extension names (or the content shows), unrepaired."""
    if not data.strip():
        raise InputError(f"{name} is empty ({len(data)} bytes); {EXPORT_HINT}")
    expected = _EXTENSIONS.get(suffix.lower())
    document = json_document(data) if expected is None else None
    if document is not None:
        kind = json_kind(document) or f"a JSON document ({json_top_level(document)})"
        raise InputError(f"{name} is {kind}, not an activity recording; {EXPORT_HINT}")
    found = _sniff(data)

    if expected == "fit" or (expected is None and found == "fit"):
        if found != "fit":
            if data[0] in (12, 14) and len(data) < 12:
                raise InputError(
                    f"{name} is a truncated FIT file ({len(data)} bytes, shorter than a FIT "
                    "header); copy or export it from the device again"
                )
            raise InputError(f"{name} is not a FIT file ({_describe_start(data)}); {EXPORT_HINT}")
        series = read_fit(data, name)
    elif expected in ("tcx", "gpx") or (expected is None and found == "xml"):
        if found != "xml":
            label = _FORMAT_NAMES[expected] if expected else "TCX or GPX"
            raise InputError(
                f"{name} is not a {label} file ({_describe_start(data)}); {EXPORT_HINT}"
            )
        root = _parse_xml(data, name)
        kind = _XML_ROOTS.get(local_name(root.tag))
        if kind is None or (expected is not None and kind != expected):
            label = _FORMAT_NAMES[expected] if expected else "TCX or GPX"
            raise InputError(
                f"{name} is not a {label} file (its XML root element is <{local_name(root.tag)}>); "
                f"{EXPORT_HINT}"
            )
        series = read_tcx(root, name) if kind == "tcx" else read_gpx(root, name)
    elif expected == "csv" or (expected is None and found == "text"):
        if found != "text":
            raise InputError(f"{name} is not a CSV file ({_describe_start(data)}); {EXPORT_HINT}")
        series = read_csv(decode_text(data), name)
    else:
        raise InputError(
            f"{name} is not an activity file this program reads ({describe_start(data)}); "
            f"{EXPORT_HINT}"
        )
    return series


def repair_series(series: ActivitySeries) -> ActivitySeries:
    """Samples in strictly increasing time from 0.0, impossible power set to NaN, pauses noted.

    The rules and their numbers are in the module docstring; each change is added to `repairs`.
    """
    notes = list(series.repairs)
    time_s = np.asarray(series.time_s, dtype=float)
    channels = {
        channel: getattr(series, channel)
        for channel in _CHANNELS
        if getattr(series, channel) is not None
    }

    latest_before = np.concatenate(([-np.inf], np.maximum.accumulate(time_s)[:-1]))
    keep = time_s > latest_before
    duplicates = int(np.count_nonzero(time_s == latest_before))
    backwards = int(np.count_nonzero(time_s < latest_before))
    if duplicates:
        notes.append(f"dropped {count_text(duplicates, 'record')} with a duplicate timestamp")
    if backwards:
        notes.append(f"dropped {count_text(backwards, 'record')} whose time went backwards")
    if not keep.all():
        time_s = time_s[keep]
        channels = {channel: values[keep] for channel, values in channels.items()}
    time_s = time_s - time_s[0]

    if "power_w" in channels:
        power_w, power_notes = repair_power(channels["power_w"])
        channels["power_w"] = power_w
        notes.extend(power_notes)

    notes.extend(_pause_notes(time_s))
    return dataclasses.replace(series, time_s=time_s, repairs=tuple(notes), **channels)


def repair_power(power_w: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Power with negative, impossible (> POWER_CAP_W) and isolated-spike samples set to NaN.

    Returns the repaired copy and a note per kind of change.
    """
    power_w = np.array(power_w, dtype=float)
    notes = []
    negative = power_w < 0
    if negative.any():
        notes.append(f"set {count_text(int(negative.sum()), 'negative power sample')} to missing")
        power_w[negative] = np.nan
    impossible = power_w > POWER_CAP_W
    if impossible.any():
        notes.append(
            f"dropped {count_text(int(impossible.sum()), 'power sample')} "
            f"above {POWER_CAP_W:.0f} W "
            f"(up to {np.nanmax(power_w[impossible]):.0f} W), which no rider can produce"
        )
        power_w[impossible] = np.nan
    spikes = isolated_spikes(power_w)
    if spikes.any():
        notes.append(
            f"dropped {count_text(int(spikes.sum()), 'isolated power spike')} (up to "
            f"{np.nanmax(power_w[spikes]):.0f} W) standing more than {SPIKE_MARGIN_W:.0f} W "
            f"above the median of the {SPIKE_WINDOW} samples around them"
        )
        power_w[spikes] = np.nan
    return power_w, notes


def isolated_spikes(power_w: np.ndarray) -> np.ndarray:
    """Mask of samples more than SPIKE_MARGIN_W above the NaN-ignoring median of their window."""
    finite = np.isfinite(power_w)
    mask = np.zeros(power_w.shape, dtype=bool)
    if not finite.any():
        return mask
    half = SPIKE_WINDOW // 2
    padded = np.pad(power_w, half, constant_values=np.nan)
    windows = sliding_window_view(padded, SPIKE_WINDOW)[finite]
    median = np.nanmedian(windows, axis=1)  # each window holds its own finite centre sample
    mask[finite] = power_w[finite] > median + SPIKE_MARGIN_W
    return mask


def format_duration(seconds: float) -> str:
    """'2 h 49 min', '42 min 10 s', '12 s': a length of time in a person's words."""
    total = round(seconds)
    hours, rest = divmod(total, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours} h {minutes} min"
    if minutes:
        return f"{minutes} min {secs} s" if secs else f"{minutes} min"
    return f"{secs} s"


def _pause_notes(time_s: np.ndarray) -> list[str]:
    """One note on the gaps longer than PAUSE_S: count, total and longest."""
    steps = np.diff(time_s)
    pauses = steps[steps > PAUSE_S]
    if pauses.size == 0:
        return []
    if pauses.size == 1:
        return [f"found 1 pause longer than {PAUSE_S:.0f} s ({format_duration(pauses[0])})"]
    return [
        f"found {pauses.size} pauses longer than {PAUSE_S:.0f} s "
        f"({format_duration(pauses.sum())} in total, longest {format_duration(pauses.max())})"
    ]


def _sniff(data: bytes) -> str | None:
    """'fit', 'xml', 'text' or None, from the first bytes."""
    if looks_like_fit(data):
        return "fit"
    start = data[:64].lstrip(b"\xef\xbb\xbf \t\r\n")
    if start.startswith(b"<"):
        return "xml"
    if looks_like_text_table(data):
        return "text"
    return None


def _describe_start(data: bytes) -> str:
    """'it is a GeoJSON course' for a JSON document PacingLab knows, else how it starts."""
    kind = json_kind(json_document(data))
    return f"it is {kind}" if kind is not None else describe_start(data)


def _no_power_text(name: str, series: ActivitySeries) -> str:
    """What a file without power is, and what to give instead."""
    if series.power_w is not None:
        what = f"{name} has a power channel with no values"
    elif NO_TIMESTAMPS_NOTE in series.repairs:
        has = "positions and elevation" if series.latitude_deg is not None else "points"
        what = (
            f"{name} is a course or route ({series.time_s.size} points with {has}, no times "
            "and no power), not a recorded ride"
        )
    else:
        channels = [
            label
            for label, values in (
                ("heart rate", series.heart_rate_bpm),
                ("speed", series.speed_mps),
                ("cadence", series.cadence_rpm),
                ("positions", series.latitude_deg),
            )
            if values is not None
        ]
        recorded = f" ({', '.join(channels)})" if channels else ""
        what = (
            f"{name} is a ride of {format_duration(series.duration_s)} recorded without a power "
            f"meter{recorded}: it has no power channel"
        )
    return (
        f"{what}; this needs a ride recorded with a power meter: export it from the device or "
        "app that recorded the power"
    )


def _parse_xml(data: bytes, name: str) -> Element:
    """The root element, parsed by defusedxml; unsafe or broken XML, and XML nested deeper than
    MAX_XML_DEPTH, is refused with InputError."""
    root = _parse_xml_document(data, name)
    if xml_deeper_than(root, MAX_XML_DEPTH):
        raise InputError(
            f"{name} nests XML elements more than {MAX_XML_DEPTH} levels deep, far more than any "
            "TCX or GPX file needs; the file is damaged: export the activity again"
        )
    return root


def xml_deeper_than(root: Element, limit: int) -> bool:
    """Whether elements nest more than `limit` levels below and including `root` (walked
    without recursion, and stopped at the first element past the limit)."""
    stack = [(root, 1)]
    while stack:
        element, depth = stack.pop()
        if depth > limit:
            return True
        stack.extend((child, depth + 1) for child in element)
    return False


def _parse_xml_document(data: bytes, name: str) -> Element:
    """The root element, parsed by defusedxml; unsafe or broken XML is refused with InputError."""
    try:
        return defusedxml.ElementTree.fromstring(data)
    except defusedxml.EntitiesForbidden as error:
        raise InputError(
            f"{name} contains XML entity declarations, which are refused for safety; "
            "export the activity again from the device or app"
        ) from error
    except defusedxml.DefusedXmlException as error:
        raise InputError(
            f"{name} refers to external XML resources, which are refused for safety; "
            "export the activity again from the device or app"
        ) from error
    except ParseError as error:
        raise InputError(
            f"{name} is not complete, well-formed XML ({error}); the file is cut off or "
            "damaged: export it again"
        ) from error
