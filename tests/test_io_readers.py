"""Activity readers on files the tests write themselves: round trips, hostile input, repairs."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import fitdecode
import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.io import read_activity, read_activity_bytes, summarise_activity
from pacinglab.io.activity import POWER_CAP_W, SPIKE_MARGIN_W
from pacinglab.io.courses import read_course

from support.writers import DEFAULT_START, write_csv, write_fit, write_gpx, write_tcx

SEMICIRCLE_DEG = 180.0 / 2**31


def _ride(count: int = 120, seed: int = 1) -> dict[str, np.ndarray]:
    """A 1 Hz ride with every channel, values chosen with fractions that formats must round."""
    rng = np.random.default_rng(seed)
    time_s = np.arange(count, dtype=float)
    return dict(
        time_s=time_s,
        power_w=200.0 + 40.0 * np.sin(time_s / 9.0) + rng.normal(0.0, 5.0, count),
        heart_rate_bpm=140.0 + 10.0 * np.sin(time_s / 30.0),
        cadence_rpm=88.0 + 3.0 * np.cos(time_s / 11.0),
        speed_mps=9.0 + 0.5 * np.sin(time_s / 13.0),
        distance_m=np.cumsum(np.full(count, 9.0123)) - 9.0123,
        latitude_deg=45.1 + 1e-4 * time_s,
        longitude_deg=6.2 + 2e-4 * time_s,
        altitude_m=400.0 + 0.37 * time_s,
    )


def _channels(ride: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {k: v for k, v in ride.items() if k not in ("time_s", "power_w")}


# --- round trips ------------------------------------------------------------------------------


@pytest.mark.parametrize("compressed", [False, True])
def test_fit_round_trip_gives_the_stored_integers_back(tmp_path: Path, compressed: bool):
    ride = _ride()
    ride["power_w"][7] = np.nan  # written as the invalid value 0xFFFF, read back as missing
    path = write_fit(
        tmp_path / "ride.fit",
        ride["time_s"],
        ride["power_w"],
        compressed_timestamps=compressed,
        **_channels(ride),
    )
    series = read_activity(path)

    assert series.source_format == "fit"
    assert series.start_time == DEFAULT_START
    assert series.repairs == ()
    np.testing.assert_array_equal(series.time_s, ride["time_s"])
    # FIT stores integers: watts, bpm and rpm to the unit, distance in cm, speed in mm/s,
    # altitude in 0.2 m from -500 m, positions in semicircles (2^31 per 180 degrees)
    np.testing.assert_array_equal(series.power_w, np.round(ride["power_w"]))
    assert np.isnan(series.power_w[7])
    np.testing.assert_array_equal(series.heart_rate_bpm, np.round(ride["heart_rate_bpm"]))
    np.testing.assert_array_equal(series.cadence_rpm, np.round(ride["cadence_rpm"]))
    np.testing.assert_allclose(series.distance_m, np.round(ride["distance_m"] * 100) / 100)
    np.testing.assert_allclose(series.speed_mps, np.round(ride["speed_mps"] * 1000) / 1000)
    expected_altitude = np.round((ride["altitude_m"] + 500) * 5) / 5 - 500
    np.testing.assert_allclose(series.altitude_m, expected_altitude, atol=1e-9)
    for channel in ("latitude_deg", "longitude_deg"):
        expected = np.round(ride[channel] / SEMICIRCLE_DEG) * SEMICIRCLE_DEG
        np.testing.assert_allclose(getattr(series, channel), expected, rtol=0, atol=1e-12)


def test_fit_writer_really_emits_compressed_timestamp_headers(tmp_path: Path):
    ride = _ride(count=40)
    path = write_fit(
        tmp_path / "c.fit", ride["time_s"], ride["power_w"], compressed_timestamps=True
    )
    with fitdecode.FitReader(path) as reader:
        offsets = [
            frame.time_offset
            for frame in reader
            if frame.frame_type == fitdecode.FIT_FRAME_DATA and frame.name == "record"
        ]
    assert offsets[0] is None  # the first record carries a full timestamp
    assert all(offset is not None for offset in offsets[1:])


def test_fit_rounds_time_to_whole_seconds_and_keeps_long_steps(tmp_path: Path):
    # 1.4 s rounds to 1 s, 2.6 s to 3 s; a 100 s step is too long for a 5-bit offset and
    # falls back to a full timestamp
    time_s = np.array([0.0, 1.4, 2.6, 102.6])
    path = write_fit(tmp_path / "r.fit", time_s, [100, 110, 120, 130], compressed_timestamps=True)
    series = read_activity(path)
    np.testing.assert_array_equal(series.time_s, [0, 1, 3, 103])
    assert series.repairs == ("found 1 pause longer than 5 s (1 min 40 s)",)


def test_chained_fit_files_are_joined_in_time_order(tmp_path: Path):
    first = write_fit(tmp_path / "a.fit", np.arange(10.0), np.full(10, 100.0))
    later = datetime(2024, 7, 6, 10, 0, 30, tzinfo=UTC)
    second = write_fit(tmp_path / "b.fit", np.arange(10.0), np.full(10, 300.0), start_time=later)
    chained = second.read_bytes() + first.read_bytes()  # the later ride stored first
    series = read_activity_bytes(chained, "chained.fit")
    np.testing.assert_array_equal(series.time_s, [*range(10), *range(30, 40)])
    np.testing.assert_array_equal(series.power_w, [100.0] * 10 + [300.0] * 10)
    assert "joined 2 chained FIT files in time order" in series.repairs
    assert series.start_time == DEFAULT_START


@pytest.mark.parametrize("course", [False, True])
def test_tcx_round_trip(tmp_path: Path, course: bool):
    ride = _ride()
    ride["time_s"] = ride["time_s"] + 0.25  # TCX times carry milliseconds
    path = write_tcx(
        tmp_path / "ride.tcx", ride["time_s"], ride["power_w"], course=course, **_channels(ride)
    )
    series = read_activity(path)
    assert series.source_format == "tcx"
    assert series.start_time == datetime(2024, 7, 6, 10, 0, 0, 250000, tzinfo=UTC)
    np.testing.assert_allclose(series.time_s, ride["time_s"] - 0.25, atol=1e-9)
    # the writer stores watts, bpm and rpm as integers, other channels as full floats
    np.testing.assert_array_equal(series.power_w, np.round(ride["power_w"]))
    np.testing.assert_array_equal(series.heart_rate_bpm, np.round(ride["heart_rate_bpm"]))
    np.testing.assert_array_equal(series.cadence_rpm, np.round(ride["cadence_rpm"]))
    for channel in ("speed_mps", "distance_m", "latitude_deg", "longitude_deg", "altitude_m"):
        np.testing.assert_array_equal(getattr(series, channel), ride[channel])


def test_gpx_round_trip_joins_segments_and_reports_it(tmp_path: Path):
    ride = _ride()
    path = write_gpx(
        tmp_path / "ride.gpx",
        ride["time_s"],
        ride["power_w"],
        segment_starts=(40, 80),
        latitude_deg=ride["latitude_deg"],
        longitude_deg=ride["longitude_deg"],
        altitude_m=ride["altitude_m"],
        heart_rate_bpm=ride["heart_rate_bpm"],
        cadence_rpm=ride["cadence_rpm"],
    )
    series = read_activity(path)
    assert series.source_format == "gpx"
    assert series.repairs == ("joined 3 track segments",)
    np.testing.assert_allclose(series.time_s, ride["time_s"], atol=1e-9)
    np.testing.assert_array_equal(series.power_w, np.round(ride["power_w"]))
    np.testing.assert_array_equal(series.heart_rate_bpm, np.round(ride["heart_rate_bpm"]))
    np.testing.assert_array_equal(series.cadence_rpm, np.round(ride["cadence_rpm"]))
    np.testing.assert_array_equal(series.latitude_deg, ride["latitude_deg"])
    np.testing.assert_array_equal(series.altitude_m, ride["altitude_m"])
    assert series.speed_mps is None and series.distance_m is None


def test_gpx_plain_power_element_is_read(tmp_path: Path):
    ride = _ride(count=20)
    path = write_gpx(
        tmp_path / "p.gpx",
        ride["time_s"],
        ride["power_w"],
        plain_power=True,
        latitude_deg=ride["latitude_deg"],
        longitude_deg=ride["longitude_deg"],
    )
    np.testing.assert_array_equal(read_activity(path).power_w, np.round(ride["power_w"]))


def test_gpx_route_without_times_reads_as_a_course(tmp_path: Path):
    ride = _ride(count=15)
    path = write_gpx(
        tmp_path / "route.gpx",
        None,
        None,
        route=True,
        latitude_deg=ride["latitude_deg"],
        longitude_deg=ride["longitude_deg"],
        altitude_m=ride["altitude_m"],
    )
    series = read_activity(path, require_power=False)
    assert series.power_w is None
    assert series.start_time is None
    np.testing.assert_array_equal(series.time_s, np.arange(15.0))
    np.testing.assert_array_equal(series.altitude_m, ride["altitude_m"])
    assert series.repairs == ("the file has no timestamps: time_s counts points, one second apart",)


def test_csv_round_trip_is_exact(tmp_path: Path):
    ride = _ride()
    path = write_csv(tmp_path / "ride.csv", ride["time_s"], ride["power_w"], **_channels(ride))
    series = read_activity(path)
    assert series.source_format == "csv"
    assert series.start_time is None
    for channel, values in ride.items():
        # repr() of a float reads back to the same float
        np.testing.assert_array_equal(getattr(series, channel), values)


def test_bytes_and_path_give_the_same_series_and_extension_case_is_ignored(tmp_path: Path):
    ride = _ride(count=30)
    path = write_fit(tmp_path / "RIDE.FIT", ride["time_s"], ride["power_w"])
    from_path = read_activity(path)
    from_bytes = read_activity_bytes(path.read_bytes(), "RIDE.FIT")
    np.testing.assert_array_equal(from_path.power_w, from_bytes.power_w)
    np.testing.assert_array_equal(from_path.time_s, from_bytes.time_s)


@pytest.mark.parametrize(("writer", "source_format"), [(write_fit, "fit"), (write_csv, "csv")])
def test_unknown_extension_is_read_by_content(tmp_path: Path, writer, source_format: str):
    ride = _ride(count=30)
    path = writer(tmp_path / "ride.dat", ride["time_s"], np.round(ride["power_w"]))
    series = read_activity(path)
    assert series.source_format == source_format
    np.testing.assert_array_equal(series.power_w, np.round(ride["power_w"]))


# --- hostile input ----------------------------------------------------------------------------


def _refusal(data: bytes, filename: str, **options) -> str:
    with pytest.raises(InputError) as caught:
        read_activity_bytes(data, filename, **options)
    message = str(caught.value)
    assert filename in message and "\n" not in message
    return message


def _fit_bytes(tmp_path: Path) -> bytes:
    ride = _ride(count=60)
    return write_fit(tmp_path / "x.fit", ride["time_s"], ride["power_w"]).read_bytes()


def test_empty_file_is_refused():
    assert "is empty (0 bytes)" in _refusal(b"", "ride.fit")


def test_truncated_fit_is_refused(tmp_path: Path):
    data = _fit_bytes(tmp_path)
    assert "truncated FIT file" in _refusal(data[: len(data) // 2], "ride.fit")
    assert "truncated FIT file" in _refusal(data[:6], "ride.fit")


def test_fit_with_a_bad_checksum_is_refused(tmp_path: Path):
    data = bytearray(_fit_bytes(tmp_path))
    data[-10] ^= 0x01  # one bit of the last record's power value
    assert "failed the FIT checksum test" in _refusal(bytes(data), "ride.fit")


def test_random_bytes_named_fit_are_refused():
    noise = np.random.default_rng(3).integers(0, 256, 2000, dtype=np.uint8).tobytes()
    message = _refusal(b"\x8f\x3a" + noise, "ride.fit")
    assert "is not a FIT file (it starts with bytes 8f 3a" in message


def test_csv_named_fit_is_refused(tmp_path: Path):
    data = write_csv(tmp_path / "x.csv", [0, 1], [100, 200]).read_bytes()
    assert "is not a FIT file (it starts with 'time_s')" in _refusal(data, "ride.fit")


def test_xml_entity_bomb_is_refused():
    bomb = (
        b'<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY a "aaaaaaaaaa">'
        b'<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;">]>'
        b"<gpx><trk><name>&c;</name></trk></gpx>"
    )
    message = _refusal(bomb, "bomb.gpx")
    assert "contains XML entity declarations, which are refused for safety" in message


def test_cut_off_gpx_is_refused(tmp_path: Path):
    ride = _ride(count=30)
    data = write_gpx(
        tmp_path / "x.gpx",
        ride["time_s"],
        ride["power_w"],
        latitude_deg=ride["latitude_deg"],
        longitude_deg=ride["longitude_deg"],
    ).read_bytes()
    assert "is not complete, well-formed XML" in _refusal(data[: len(data) * 2 // 3], "ride.gpx")


def test_gpx_without_power_is_refused_only_when_power_is_required(tmp_path: Path):
    ride = _ride(count=30)
    data = write_gpx(
        tmp_path / "x.gpx",
        ride["time_s"],
        None,
        latitude_deg=ride["latitude_deg"],
        longitude_deg=ride["longitude_deg"],
    ).read_bytes()
    assert "has no power channel" in _refusal(data, "ride.gpx")
    assert read_activity_bytes(data, "ride.gpx", require_power=False).power_w is None


def test_csv_without_power_column_is_refused():
    data = b"time,heart_rate\n0,120\n1,121\n"
    assert "has no power channel" in _refusal(data, "ride.csv")


def test_csv_with_unknown_columns_is_refused():
    message = _refusal(b"foo,bar\n1,2\n", "ride.csv")
    assert "has no column this reader knows (columns: foo, bar)" in message


def test_csv_without_time_column_is_refused_rather_than_assumed_1hz():
    assert "has no time column (columns: power, hr)" in _refusal(b"power,hr\n100,120\n", "ride.csv")


def test_tcx_named_gpx_is_refused(tmp_path: Path):
    data = write_tcx(tmp_path / "x.tcx", [0, 1], [100, 200]).read_bytes()
    message = _refusal(data, "ride.gpx")
    assert "is not a GPX file (its XML root element is <TrainingCenterDatabase>)" in message


def test_binary_garbage_with_unknown_extension_is_refused():
    assert "is not an activity file this program reads" in _refusal(b"\x00\x01\x02", "x.bin")


def test_missing_file_is_refused(tmp_path: Path):
    with pytest.raises(InputError, match="does not exist"):
        read_activity(tmp_path / "nowhere.fit")


# --- repairs ----------------------------------------------------------------------------------


def test_spikes_at_known_indices_are_dropped_and_nothing_else(tmp_path: Path):
    rng = np.random.default_rng(7)
    count = 1200
    time_s = np.arange(count, dtype=float)
    power_w = np.clip(200.0 + rng.normal(0.0, 25.0, count), 0, None)
    power_w[600:606] = [900.0, 1250.0, 1300.0, 1200.0, 1000.0, 800.0]  # a real 6 s sprint
    power_w[700:703] = [1400.0, 1500.0, 1350.0]  # a 3 s kick: the shortest effort kept
    clean = power_w.copy()
    spikes = {100: 1500.0, 400: 1900.0, 401: 1800.0, 800: 25000.0, 801: 21733.0}
    for index, value in spikes.items():
        power_w[index] = value
    power_w[900] = -30.0
    path = write_csv(tmp_path / "spiky.csv", time_s, power_w)

    series = read_activity(path)

    dropped = np.flatnonzero(np.isnan(series.power_w))
    np.testing.assert_array_equal(dropped, [100, 400, 401, 800, 801, 900])
    kept = np.isfinite(series.power_w)
    np.testing.assert_array_equal(series.power_w[kept], clean[kept])
    assert series.repairs == (
        "set 1 negative power sample to missing",
        f"dropped 2 power samples above {POWER_CAP_W:.0f} W (up to 25000 W), "
        "which no rider can produce",
        "dropped 3 isolated power spikes (up to 1900 W) standing more than "
        f"{SPIKE_MARGIN_W:.0f} W above the median of the 5 samples around them",
    )


def test_duplicate_and_backward_timestamps_are_dropped(tmp_path: Path):
    time_s = [0.0, 1.0, 2.0, 2.0, 3.0, 2.5, 4.0, 5.0]
    power_w = [100.0, 110.0, 120.0, 999.0, 130.0, 998.0, 140.0, 150.0]
    series = read_activity(write_csv(tmp_path / "t.csv", time_s, power_w))
    np.testing.assert_array_equal(series.time_s, [0, 1, 2, 3, 4, 5])
    np.testing.assert_array_equal(series.power_w, [100, 110, 120, 130, 140, 150])
    assert series.repairs == (
        "dropped 1 record with a duplicate timestamp",
        "dropped 1 record whose time went backwards",
    )


def test_fit_with_a_backward_timestamp(tmp_path: Path):
    path = write_fit(tmp_path / "b.fit", [0, 1, 2, 1, 3], [100, 110, 120, 999, 130])
    series = read_activity(path)
    np.testing.assert_array_equal(series.time_s, [0, 1, 2, 3])
    assert series.repairs == ("dropped 1 record whose time went backwards",)


def test_pauses_are_reported_with_count_total_and_longest(tmp_path: Path):
    # 100 s riding, a 301 s step (99 -> 400), 100 s riding, a 20 s step (499 -> 519), 10 s
    time_s = np.concatenate([np.arange(100.0), 400 + np.arange(100.0), 519 + np.arange(10.0)])
    series = read_activity(write_csv(tmp_path / "p.csv", time_s, np.full(time_s.size, 200.0)))
    assert series.repairs == (
        "found 2 pauses longer than 5 s (5 min 21 s in total, longest 5 min 1 s)",
    )
    summary = summarise_activity(series)
    assert summary.duration_s == 528.0
    assert summary.recorded_s == 528.0 - 301.0 - 20.0  # the steps of 1 s, pauses left out


def test_malformed_csv_rows_are_skipped_and_counted():
    data = b"time,power\n0,100\n1,110\n2,120,7\nabc,1\n3,130\n4\n"
    series = read_activity_bytes(data, "m.csv")
    np.testing.assert_array_equal(series.time_s, [0, 1, 3])
    assert series.repairs == ("skipped 3 malformed rows (first at line 4)",)
    last = read_activity_bytes(b"time,power\n0,100\n1,110\n01:02\n", "l.csv")
    assert last.repairs == ("skipped the malformed last row (line 4)",)


# --- CSV header spellings ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("header", "cell", "channel", "expected"),
    [
        ("heart_rate", "150", "heart_rate_bpm", 150.0),
        ("Heart Rate", "150", "heart_rate_bpm", 150.0),
        ("HeartRate", "150", "heart_rate_bpm", 150.0),
        ("HR", "150", "heart_rate_bpm", 150.0),
        ("bpm", "150", "heart_rate_bpm", 150.0),
        ("cad", "90", "cadence_rpm", 90.0),
        ("RPM", "90", "cadence_rpm", 90.0),
        ("speed", "10", "speed_mps", 10.0),
        ("speed_kph", "36", "speed_mps", 10.0),
        ("km/h", "36", "speed_mps", 10.0),
        ("Speed (km/h)", "36", "speed_mps", 10.0),
        ("kph", "36", "speed_mps", 10.0),
        ("distance_m", "1500", "distance_m", 1500.0),
        ("km", "1.5", "distance_m", 1500.0),
        ("Distance (km)", "1.5", "distance_m", 1500.0),
        ("lat", "45.5", "latitude_deg", 45.5),
        ("Lng", "6.25", "longitude_deg", 6.25),
        ("longitude", "6.25", "longitude_deg", 6.25),
        ("ELE", "812.5", "altitude_m", 812.5),
        ("elevation", "812.5", "altitude_m", 812.5),
        ("alt", "812.5", "altitude_m", 812.5),
    ],
)
def test_csv_channel_spellings(header: str, cell: str, channel: str, expected: float):
    data = f"time,power,{header}\n0,100,{cell}\n1,100,{cell}\n".encode()
    series = read_activity_bytes(data, "s.csv")
    np.testing.assert_allclose(getattr(series, channel), [expected, expected])


@pytest.mark.parametrize(
    ("time_header", "power_header"),
    [
        ("time", "power"),
        ("Secs", "Watts"),
        ("seconds", "pwr"),
        ("time_s", "power_w"),
        ("Elapsed", "POWER"),
        ("elapsed_s", "Power W"),
        ("sec", "power (W)"),
    ],
)
def test_csv_time_and_power_spellings(time_header: str, power_header: str):
    data = f"{time_header};{power_header}\n0;100\n1;150\n".encode()
    series = read_activity_bytes(data, "s.csv")
    np.testing.assert_array_equal(series.power_w, [100.0, 150.0])
    np.testing.assert_array_equal(series.time_s, [0.0, 1.0])


def test_csv_clock_and_iso_times():
    clock = read_activity_bytes(b"time,power\n00:59:59,100\n01:00:01,110\n", "c.csv")
    np.testing.assert_array_equal(clock.time_s, [0.0, 2.0])
    iso = read_activity_bytes(
        b"timestamp,watts\n2024-07-06T10:00:00Z,100\n2024-07-06T10:00:01.5Z,110\n", "i.csv"
    )
    np.testing.assert_array_equal(iso.time_s, [0.0, 1.5])
    assert iso.start_time == datetime(2024, 7, 6, 10, tzinfo=UTC)


# --- summary ----------------------------------------------------------------------------------


def test_summary_of_a_ride_with_a_pause(tmp_path: Path):
    # 10 s at 100 W (t = 0..9), a 20 s pause, then 10 s at 300 W (t = 30..39)
    time_s = np.concatenate([np.arange(10.0), 30 + np.arange(10.0)])
    power_w = np.concatenate([np.full(10, 100.0), np.full(10, 300.0)])
    distance_m = np.concatenate([np.arange(10.0) * 5, 100 + np.arange(10.0) * 8])
    heart_rate = np.concatenate([np.full(10, 120.0), np.full(10, 160.0)])
    path = write_csv(tmp_path / "s.csv", time_s, power_w, distance_m=distance_m, hr=heart_rate)
    summary = summarise_activity(read_activity(path))
    assert summary.duration_s == 39.0
    assert summary.records == 20
    assert summary.recorded_s == 18.0  # eighteen 1 s steps; the 21 s step is a pause
    assert summary.mean_power_recorded_w == 200.0  # (10 * 100 + 10 * 300) / 20
    assert summary.mean_power_elapsed_w == pytest.approx(4000.0 / 40)  # 40 one-second slots
    assert summary.max_power_w == 300.0
    assert summary.work_kj == pytest.approx(4.0)  # 4000 J on the 1 Hz grid
    assert summary.distance_m == 172.0  # 100 + 9 * 8 - 0
    assert summary.mean_heart_rate_bpm == 140.0 and summary.max_heart_rate_bpm == 160.0
    as_dict = summary.to_dict()
    assert as_dict["repairs"] == ["found 1 pause longer than 5 s (21 s)"]
    assert as_dict["source_format"] == "csv" and as_dict["start_time"] is None


def test_fitcsv_dump_records_with_semicircle_positions():
    # FitCSVTool writes one Data row per message with (field, value, units) triples; FIT
    # timestamps count from 1989-12-31: 1100000000 + 631065600 = 1731065600 Unix seconds,
    # which is 2024-11-08T11:33:20Z
    data = (
        b"Type,Local Number,Message,Field 1,Value 1,Units 1,Field 2,Value 2,Units 2,"
        b"Field 3,Value 3,Units 3\n"
        b"Definition,0,record,timestamp,1,,power,1,,position_lat,1,\n"
        b"Data,0,record,timestamp,1100000000,s,power,250,watts,position_lat,536870912,semicircles\n"
        b"Data,0,event,timestamp,1100000001,s,,,,,,\n"
        b"Data,0,record,timestamp,1100000002,s,power,260,watts,position_lat,-536870912,semicircles\n"
    )
    series = read_activity_bytes(data, "dump.csv")
    np.testing.assert_array_equal(series.time_s, [0.0, 2.0])
    np.testing.assert_array_equal(series.power_w, [250.0, 260.0])
    np.testing.assert_array_equal(series.latitude_deg, [45.0, -45.0])  # 2^29 semicircles
    assert series.start_time == datetime(2024, 11, 8, 11, 33, 20, tzinfo=UTC)


def test_xml_external_entity_is_refused():
    data = (
        b'<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        b"<gpx>&x;</gpx>"
    )
    assert "refused for safety" in _refusal(data, "ext.gpx")


def test_summary_of_a_course_without_power_measures_the_track(tmp_path: Path):
    # ten points 0.001 degree of latitude apart on a meridian: 9 * 6371 km * pi / 180 * 1e-3
    latitude_deg = 45.0 + 1e-3 * np.arange(10)
    path = write_gpx(
        tmp_path / "course.gpx",
        np.arange(10.0),
        None,
        latitude_deg=latitude_deg,
        longitude_deg=np.full(10, 6.0),
    )
    summary = summarise_activity(read_activity(path, require_power=False))
    assert summary.distance_m == pytest.approx(9 * 6_371_000 * np.pi / 180 * 1e-3, rel=1e-9)
    assert summary.mean_power_recorded_w is None and summary.work_kj is None


@pytest.mark.parametrize(
    ("read", "kind"), [(read_activity, "an activity file"), (read_course, "a course file")]
)
def test_a_missing_file_or_a_folder_is_named_with_what_to_do(read, kind, tmp_path) -> None:
    with pytest.raises(InputError, match=r"missing\.fit does not exist; check the file name"):
        read(tmp_path / "missing.fit")
    with pytest.raises(InputError, match=f"is a folder, not {kind}; export"):
        read(tmp_path)
