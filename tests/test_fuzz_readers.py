"""Every reader against damaged and hostile input: it reads the file or refuses it with its own
`InputError`, never another exception, within a time limit per file and in bounded memory.

First the cases that once crashed (each with the exception it raised), then Hypothesis: bytes
overwritten, cut off or inserted in files the tests generate (FIT, TCX, GPX, CSV, GeoJSON) and
in the real files of ../shared/data (skipped when absent), and arbitrary bytes under each
extension. Hypothesis runs derandomized with a fixed number of examples, so the suite sees the
same files every run (about 30 s in all); `benchmarks/fuzz_readers.py` runs the same
mutations for longer.
"""

from __future__ import annotations

import json
import random
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

try:
    import resource
except ImportError:  # not on Windows
    resource = None

from pacinglab.errors import InputError
from pacinglab.io import read_activity_bytes
from pacinglab.io.activity import MAX_XML_DEPTH
from pacinglab.io.courses import read_course_bytes
from pacinglab.io.file_kinds import MAX_JSON_DEPTH, json_depth
from pacinglab.io.plans import parse_power_plan

from support.fuzz_seeds import REAL_FILES, generated_files
from support.subjects import SHARED_DATA
from support.writers import write_fit

TIME_LIMIT_MS = 5_000
"""Per file: the largest fuzzed real file (148 kB of FIT) reads in about 0.6 s here."""
MEMORY_FACTOR = 50
MEMORY_FLOOR_BYTES = 300_000_000
"""While a file of n bytes is read, the process may map at most 50 n + 300 MB more address
space (RLIMIT_AS): a larger allocation is a MemoryError, which fails the test (the readers
let it through). A 20 MB CSV reads in about 100 MB above its own bytes
(benchmarks/bench_upload_memory.py)."""
EXAMPLES = 40
REAL_EXAMPLES = 6


def _settings(examples: int) -> settings:
    return settings(
        max_examples=examples,
        derandomize=True,
        database=None,
        deadline=TIME_LIMIT_MS,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def read_activity_or_course(data: bytes, name: str) -> None:
    """The reader a file of this name goes to: courses for .geojson, both for the others."""
    if not name.endswith((".geojson", ".json")):
        read_activity_bytes(data, name, require_power=False)
    read_course_bytes(data, name)


@contextmanager
def memory_limit(extra_bytes: int) -> Iterator[None]:
    """The process may map at most `extra_bytes` more address space inside the block (Linux;
    elsewhere no limit)."""
    status = Path("/proc/self/status")
    if resource is None or not status.is_file():
        yield
        return
    size_kb = next(
        int(line.split()[1])
        for line in status.read_text().splitlines()
        if line.startswith("VmSize")
    )
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = size_kb * 1024 + extra_bytes
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def assert_reads_or_refuses(read: Callable[[bytes, str], object], data: bytes, name: str) -> None:
    """`read` returns, or raises InputError with a message, within the memory bound."""
    with memory_limit(MEMORY_FACTOR * len(data) + MEMORY_FLOOR_BYTES):
        try:
            read(data, name)
        except InputError as error:
            assert str(error), "an InputError says what is wrong"


# -- the cases that crashed, one by one ---------------------------------------------------


@pytest.mark.parametrize(
    ("data", "why"),
    [
        (b"time_s,power_w\n0,100\r1,200\n", "a bare CR inside (csv.Error: new-line character)"),
        (b"time_s,power_w\r0,100\r1,200\r", "an old Mac export: CR only"),
        (b"time_s,power_w\r\n0,100\r1,200\n", "CRLF, CR and LF mixed"),
    ],
)
def test_csv_lines_may_end_in_cr(data: bytes, why: str) -> None:
    series = read_activity_bytes(data, "mac.csv")
    np.testing.assert_array_equal(series.time_s, [0.0, 1.0], err_msg=why)
    np.testing.assert_array_equal(series.power_w, [100.0, 200.0], err_msg=why)


def test_a_course_csv_may_end_its_lines_in_cr() -> None:
    rows = "\r".join(f"{d},{100 + d / 100:.2f}" for d in range(0, 1001, 50))
    course = read_course_bytes(f"distance_m,elevation_m\r{rows}\r".encode(), "mac.csv")
    # 1000 m from the first row to the last, rising 1 m every 100 m
    assert course.length_m == pytest.approx(1000.0)
    assert course.elevation_m[-1] - course.elevation_m[0] == pytest.approx(10.0, abs=0.5)


def test_a_power_plan_may_end_its_lines_in_cr() -> None:
    # csv.Error ("new-line character seen in unquoted field") before
    plan = parse_power_plan("distance_m,power_w\r0,250\r\n100,300\r")
    np.testing.assert_array_equal(plan.start_m, [0.0, 100.0])
    np.testing.assert_array_equal(plan.power_w, [250.0, 300.0])


def test_epoch_milliseconds_are_read_as_unix_time() -> None:
    # 1.7e12 ms is 2023-11-14T22:13:20Z; the second row is 1.5 s later (it raised "year 55840
    # is out of range" when read as seconds)
    series = read_activity_bytes(b"time,power\n1.7e12,100\n1700000001500,110\n", "ms.csv")
    assert series.start_time == datetime(2023, 11, 14, 22, 13, 20, tzinfo=UTC)
    np.testing.assert_allclose(series.time_s, [0.0, 1.5])


def test_epoch_seconds_stay_seconds() -> None:
    series = read_activity_bytes(b"time,power\n1700000000,100\n1700000002,110\n", "s.csv")
    assert series.start_time == datetime(2023, 11, 14, 22, 13, 20, tzinfo=UTC)
    np.testing.assert_allclose(series.time_s, [0.0, 2.0])


@pytest.mark.parametrize("time", ["1e300", "1e14", "123456789012345678"])
def test_a_time_too_large_for_any_clock_is_refused_naming_its_line(time: str) -> None:
    # 1e300 raised OverflowError ("timestamp out of range"); 1e14 ms is past the year 5000
    data = f"time,power\n0,100\n{time},110\n".encode()
    with pytest.raises(InputError, match=f"has the time {time} at line 3, too large"):
        read_activity_bytes(data, "big.csv")


def test_a_clock_time_that_overflows_is_a_malformed_row() -> None:
    # 1e308 minutes is infinite seconds: the row is skipped, not a ride of infinite length
    data = b"time,power\n0,100\n1e308:00:00,50\n2,110\n"
    series = read_activity_bytes(data, "clock.csv")
    np.testing.assert_array_equal(series.time_s, [0.0, 2.0])
    assert series.repairs[0] == "skipped the malformed row (line 3)"


def test_a_recording_spanning_decades_is_refused() -> None:
    # a damaged timestamp 40 years on: 1 Hz power would be 1.26e9 samples (10 GB)
    data = b"time,power\n1700000000,100\n2962044800,110\n"  # 14607 days = 1262044800 s
    with pytest.raises(InputError, match=r"spans 14607 days .* a timestamp is damaged"):
        read_activity_bytes(data, "far.csv")


def test_fitcsv_timestamps_outside_32_bits_are_refused() -> None:
    header = "Type,Local Number,Message,Field 1,Value 1,Units 1,Field 2,Value 2,Units 2\n"
    row = "Data,1,record,timestamp,{},s,power,200,watts\n"
    data = (header + row.format(1e300) + row.format(1e300 + 1)).encode()
    with pytest.raises(InputError, match="not a FIT time"):
        read_activity_bytes(data, "dump.csv")


def _nested(depth: int) -> str:
    return "[" * depth + "]" * depth


@pytest.mark.parametrize(
    ("document", "depth"),
    [
        (_nested(200_000), 200_000),  # RecursionError in json.loads
        ('{"type":"LineString","coordinates":[[5,45,1],' + _nested(5_000) + "]}", 5_002),
        ('{"type":"Feature","properties":{"a":' + _nested(101) + "}}", 103),
    ],
)
@pytest.mark.parametrize("name", ["deep.geojson", "deep.json", "deep"])
def test_deeply_nested_json_is_refused_before_parsing(document: str, depth: int, name: str):
    with pytest.raises(InputError, match=f"nests arrays and objects {depth} levels deep"):
        read_course_bytes(document.encode(), name)


def test_an_activity_that_is_deep_json_is_not_an_activity() -> None:
    with pytest.raises(InputError, match="is not an activity file this program reads"):
        read_activity_bytes(_nested(200_000).encode(), "deep")


def test_trackpoints_nested_in_each_other_are_refused_in_a_second() -> None:
    # 100,000 levels (2.4 MB): the TCX reader reads each Trackpoint's descendants, so this took
    # minutes (quadratic), holding a server thread
    data = b"<TrainingCenterDatabase>" + b"<Trackpoint>" * 100_000 + b"</Trackpoint>" * 100_000
    data += b"</TrainingCenterDatabase>"
    started = time.perf_counter()
    with pytest.raises(InputError, match=f"nests XML elements more than {MAX_XML_DEPTH} levels"):
        read_activity_bytes(data, "nested.tcx")
    assert time.perf_counter() - started < TIME_LIMIT_MS / 1000


@pytest.mark.parametrize(("inner", "refused"), [(MAX_XML_DEPTH - 1, False), (MAX_XML_DEPTH, True)])
def test_xml_may_nest_100_elements_deep(inner: int, refused: bool) -> None:
    # the root and `inner` elements inside it: 100 levels are read, 101 refused
    data = b"<gpx>" + b"<a>" * inner + b"</a>" * inner + b"</gpx>"
    message = "nests XML elements" if refused else "without track or route points"
    with pytest.raises(InputError, match=message):
        read_activity_bytes(data, "deep.gpx")


@pytest.mark.parametrize(
    ("text", "depth"),
    [
        ("1", 0),
        ("[]", 1),
        ('{"a": [1, {"b": []}]}', 4),
        ('["[[[[", "\\"]]]"]', 1),  # brackets inside strings, escaped quotes included
        ('{"é": ["ü"]}', 2),
    ],
)
def test_json_depth_counts_brackets_outside_strings(text: str, depth: int) -> None:
    assert json_depth(text.encode()) == depth
    assert depth <= MAX_JSON_DEPTH


def test_a_fit_file_with_a_damaged_field_size_is_refused(tmp_path: Path) -> None:
    # the timestamp field of the record definition (offset 44: after the 14-byte header, the
    # 15-byte file_id definition, its 8-byte message and the record definition's 6 bytes)
    # claims 3 bytes instead of 4; fitdecode raised TypeError
    data = bytearray(
        write_fit(tmp_path / "s.fit", np.arange(60.0), np.full(60, 200.0)).read_bytes()
    )
    assert data[43:46] == bytes([253, 4, 0x86])
    data[44] = 3
    with pytest.raises(InputError, match=r"s\.fit is a damaged FIT file whose messages cannot be"):
        read_activity_bytes(bytes(data), "s.fit")


SIZE_ERRORS = {
    "Edge810-Vector-2013-08-16-15-35-10.fit": (3,),
    "Weather_XDATA_2016_02_06_13_01_22.fit": (2, 3, 4),
    "sweatpy-ardennes-4078723797.fit": (4,),
}
"""Of five copies of each real FIT ride with 12 bytes overwritten (random.Random(1), files in
name order), those that made fitdecode raise `ValueError: size`: a 500 in the API, exit 1
("internal error") in `pacinglab info`."""


def test_real_fit_files_that_broke_fitdecode_are_refused_as_damaged(shared_data: Path) -> None:
    rng = random.Random(1)
    refused = []
    for path in sorted((shared_data / "rides").glob("*.fit")):
        original = path.read_bytes()
        for copy in range(5):
            data = bytearray(original)
            for _ in range(12):
                data[rng.randrange(len(data))] = rng.randrange(256)
            if copy not in SIZE_ERRORS.get(path.name, ()):
                continue
            with pytest.raises(InputError, match=r"messages cannot be decoded \(ValueError: size"):
                read_activity_bytes(bytes(data), path.name)
            refused.append((path.name, copy))
    assert len(refused) == 5


# -- Hypothesis: mutated generated files ----------------------------------------------------


@st.composite
def mutated(draw: st.DrawFn, data: bytes) -> bytes:
    """`data` with a few bytes overwritten, a run inserted or deleted, or its end cut off."""
    damaged = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["overwrite", "insert", "delete", "truncate"]))
        if not damaged:
            break
        at = draw(st.integers(0, len(damaged) - 1))
        if kind == "overwrite":
            for offset in range(draw(st.integers(1, 12))):
                damaged[(at + offset) % len(damaged)] = draw(st.integers(0, 255))
        elif kind == "insert":
            damaged[at:at] = draw(
                st.one_of(
                    st.binary(min_size=1, max_size=16),
                    st.sampled_from([b"\r", b"\x00", b"[[[[", b"1e300", b"-", b"<x>", b'"']),
                )
            )
        elif kind == "delete":
            del damaged[at : at + draw(st.integers(1, 64))]
        else:
            del damaged[at:]
    return bytes(damaged)


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> dict[str, bytes]:
    return generated_files(tmp_path_factory.mktemp("fuzz-readers"))


@pytest.mark.parametrize(
    "name", ["ride.fit", "ride.tcx", "ride.gpx", "ride.csv", "route.geojson", "route.json"]
)
def test_mutated_generated_files_read_or_are_refused(generated: dict[str, bytes], name: str):
    data = generated[name]
    read_activity_or_course(data, name)  # the undamaged file reads

    @_settings(EXAMPLES)
    @given(damaged=mutated(data))
    def run(damaged: bytes) -> None:
        assert_reads_or_refuses(read_activity_or_course, damaged, name)

    run()


@pytest.mark.parametrize("name", ["x.fit", "x.tcx", "x.gpx", "x.csv", "x.geojson", "x"])
def test_arbitrary_bytes_are_refused_or_read(name: str) -> None:
    @_settings(EXAMPLES)
    @given(data=st.binary(max_size=2_000))
    def run(data: bytes) -> None:
        assert_reads_or_refuses(read_activity_or_course, data, name)

    run()


@pytest.mark.parametrize("name", ["x.csv", "x.geojson", "x.gpx"])
def test_arbitrary_text_is_refused_or_read(name: str) -> None:
    alphabet = st.sampled_from([*'0123456789.,;:-+eE\t\r\n "[]{}<>/TZ', "lat", "ele"])
    header = {
        "x.csv": "time,power,distance,lat,lon,ele\n",
        "x.geojson": '{"type":"LineString","coordinates":',
        "x.gpx": '<gpx><trk><trkseg><trkpt lat="45" lon="5"><ele>',
    }[name]

    @_settings(EXAMPLES)
    @given(text=st.lists(alphabet, max_size=400).map("".join))
    def run(text: str) -> None:
        assert_reads_or_refuses(read_activity_or_course, (header + text).encode(), name)

    run()


# -- Hypothesis: huge spans and denormal numbers in a course ---------------------------------
# A course's length is memory (the elevation is cleaned on a 1 m grid): two points 10⁶ km
# apart once asked for 10⁹ grid points. Distances and positions from the whole range of
# floats, denormals included, and smoothings between 0 and 1 m, each read in bounded memory
# or refused.

SPAN_M = st.one_of(
    st.sampled_from([5e-324, 2.2e-309, 1e9, 1e7, 1_000_001.0, 10_000.5, 150.0]),
    st.floats(min_value=1e6, max_value=1e12),
    st.floats(min_value=0.0, max_value=1e308, allow_nan=False, allow_infinity=False),
    st.floats(min_value=0.0, max_value=1e-300),
)


@_settings(EXAMPLES)
@given(
    spans=st.lists(SPAN_M, min_size=1, max_size=6),
    rises=st.lists(
        st.one_of(st.floats(-100.0, 100.0), st.floats(-1e308, 1e308, allow_nan=False)),
        min_size=7,
        max_size=7,
    ),
)
@example(spans=[1e9], rises=[0.0] * 7)  # the 44-byte course that once took 15 GB
@example(spans=[1e7], rises=[0.0] * 7)  # 10,000 km: once 1.15 GB
@example(spans=[5e-324, 2.2e-309, 150.0], rises=[0.0] * 7)
def test_course_csvs_of_any_span_read_or_are_refused(spans: list[float], rises: list[float]):
    distance_m = np.concatenate(([0.0], np.cumsum(spans)))
    rows = "".join(f"{float(d)!r},{h!r}\n" for d, h in zip(distance_m, rises, strict=False))
    assert_reads_or_refuses(read_course_bytes, f"distance_m,elevation_m\n{rows}".encode(), "c.csv")


@_settings(EXAMPLES)
@given(
    positions=st.lists(
        st.tuples(st.floats(-180, 180), st.floats(-90, 90), st.floats(-1e4, 1e4)),
        min_size=2,
        max_size=6,
    )
)
def test_geojson_tracks_anywhere_on_earth_read_or_are_refused(positions) -> None:
    document = {"type": "LineString", "coordinates": [list(point) for point in positions]}
    assert_reads_or_refuses(read_course_bytes, json.dumps(document).encode(), "c.geojson")


@_settings(EXAMPLES)
@given(smoothing_m=st.floats(min_value=0.0, max_value=1.0, exclude_min=True, exclude_max=True))
def test_a_smoothing_finer_than_the_grid_is_refused(smoothing_m: float) -> None:
    data = b"distance_m,elevation_m\n0,0\n500,10\n1000,0\n"
    with pytest.raises(InputError, match="finer than the smoothing grid"):
        read_course_bytes(data, "c.csv", smoothing_m=smoothing_m)


# -- Hypothesis: mutated real files ----------------------------------------------------------
# The smallest of each kind: a damaged FIT file is decoded to its end before its checksum
# fails (0.2 s for this one, 0.6 s for the 148 kB Edge 810 ride, which
# benchmarks/fuzz_readers.py adds with the other rides).


@pytest.mark.parametrize("relative", REAL_FILES)
def test_mutated_real_files_read_or_are_refused(relative: str) -> None:
    path = SHARED_DATA / relative
    if not path.is_file():
        pytest.skip(f"real data file {path} is absent (../shared/data sits beside the project)")
    data = path.read_bytes()
    read = read_course_bytes if path.suffix == ".geojson" else read_activity_bytes

    @_settings(REAL_EXAMPLES)
    @given(damaged=mutated(data))
    def run(damaged: bytes) -> None:
        assert_reads_or_refuses(read, damaged, path.name)

    run()


def test_pacinglab_info_on_a_damaged_fit_file_exits_2_saying_what_is_wrong(cli, tmp_path: Path):
    # the field-size damage above made `pacinglab info` exit 1 with "internal error (TypeError)"
    path = write_fit(tmp_path / "s.fit", np.arange(60.0), np.full(60, 200.0))
    data = bytearray(path.read_bytes())
    data[44] = 3
    path.write_bytes(bytes(data))
    code, _, err = cli("info", path)
    assert code == 2
    assert "s.fit is a damaged FIT file whose messages cannot be decoded" in err
    assert "copy or export it from the device again" in err
    assert "internal error" not in err
