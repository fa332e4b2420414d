"""The readers on real third-party files (../shared/data, see its MANIFEST.md).

Reference numbers come from the MANIFEST and, for FIT files, from the session message the
recording device wrote itself (total_elapsed_time, total_distance, avg_power, max_power), which
this reader never uses, so agreeing with it is an independent check.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pacinglab.io import power_1hz, read_activity, summarise_activity
from pacinglab.io.activity import POWER_CAP_W

REAL_FILES = [
    "rides/sweatpy-ardennes-4078723797.fit",
    "rides/Edge810-Vector-2013-08-16-15-35-10.fit",
    "rides/2019-02-17-062644-ELEMNT-297E-195-0.fit",
    "rides/null_compressed_speed_dist.fit",
    "rides/Weather_XDATA_2016_02_06_13_01_22.fit",
    "rides/Karoo-Botley_BW_Swanmore_Wickham-2025-05-09-1238.fit",
    "rides/20130717_143733.fit",
    "rides/UrbanBiker2019-04-18_16-12.gpx",
    "tests/peripedal-step-test.csv",
    "tests/bsx-ramp-test-fitcsv.csv",
]


def test_the_list_covers_every_ride_and_test_file(shared_data: Path):
    present = {
        f"{folder}/{path.name}"
        for folder in ("rides", "tests")
        for path in (shared_data / folder).iterdir()
    }
    assert present == set(REAL_FILES)


@pytest.mark.parametrize("relative", REAL_FILES)
def test_every_real_file_reads_into_a_clean_series(shared_data: Path, relative: str):
    series = read_activity(shared_data / relative)
    assert series.time_s[0] == 0.0
    assert np.all(np.diff(series.time_s) > 0)
    power = series.power_w[np.isfinite(series.power_w)]
    assert power.size > 0.9 * series.time_s.size  # each file has power in nearly every record
    assert power.min() >= 0 and power.max() <= POWER_CAP_W
    for channel in ("speed_mps", "heart_rate_bpm", "cadence_rpm", "altitude_m", "distance_m"):
        values = getattr(series, channel)
        if values is not None:
            assert values.shape == series.time_s.shape


def _summary(shared_data: Path, relative: str):
    series = read_activity(shared_data / relative)
    return series, summarise_activity(series)


def test_sweatpy_ardennes(shared_data: Path):
    # MANIFEST: 57.6 km, 139 min, mean 219 W; the session says 8355.6 s, 57567.24 m, 219 W
    series, summary = _summary(shared_data, "rides/sweatpy-ardennes-4078723797.fit")
    assert summary.records == 8357
    assert summary.duration_s == pytest.approx(8355.6, abs=1.0)  # FIT records are whole seconds
    assert summary.mean_power_recorded_w == pytest.approx(219.0, abs=0.5)  # device rounds
    assert summary.distance_m == pytest.approx(57567.24, abs=1.0)
    assert series.repairs == ()  # a clean ride: its 1022 W sprint is not a spike


def test_edge810_vector(shared_data: Path):
    # MANIFEST: 41.3 km, 78 min, mean 275 W; session: 4700.05 s, 41339.38 m, 276 W, max 619 W
    series, summary = _summary(shared_data, "rides/Edge810-Vector-2013-08-16-15-35-10.fit")
    assert summary.duration_s == pytest.approx(4700.0, abs=1.0)
    assert summary.mean_power_recorded_w == pytest.approx(275.5, abs=1.0)
    assert summary.max_power_w == 619.0
    # the last record's distance (41337.47 m) is 2 m short of the session total
    assert summary.distance_m == pytest.approx(41339.38, abs=5.0)
    assert series.repairs == ()


def test_elemnt_long_stops_are_reported(shared_data: Path):
    # MANIFEST: 393 min elapsed with long stops; session: elapsed 23595 s, timer 13471 s
    series, summary = _summary(shared_data, "rides/2019-02-17-062644-ELEMNT-297E-195-0.fit")
    assert summary.duration_s / 60 == pytest.approx(393.0, abs=1.0)
    assert series.repairs == (
        "found 48 pauses longer than 5 s (2 h 49 min in total, longest 42 min 10 s)",
    )
    # moving time: the timer stopped in pauses; our 5 s rule finds 13437 s of 13471 s
    assert summary.recorded_s == pytest.approx(13471.0, rel=0.01)
    # pauses count as 0 W on the elapsed grid: mean falls from 103 W recorded to 58 W elapsed
    assert summary.mean_power_recorded_w == pytest.approx(102.6, abs=0.5)
    assert summary.mean_power_elapsed_w == pytest.approx(58.1, abs=0.5)
    assert summary.distance_m == pytest.approx(78940.55, abs=5.0)


def test_null_compressed_speed_distance(shared_data: Path):
    # MANIFEST: Zwift, 13.4 km, 30 min; distance and speed come from compressed_speed_distance
    series, summary = _summary(shared_data, "rides/null_compressed_speed_dist.fit")
    assert summary.records == 1808
    assert summary.duration_s == pytest.approx(30 * 60, abs=15)  # 1807 s
    assert summary.distance_m == pytest.approx(13400.14, abs=5.0)  # session total_distance
    assert np.isfinite(series.speed_mps).all() and np.isfinite(series.distance_m).all()
    assert summary.mean_power_recorded_w == pytest.approx(123.0, abs=0.5)  # session avg_power


def test_weather_xdata_developer_fields_do_not_break_the_reader(shared_data: Path):
    # MANIFEST: 59.4 km, developer (XDATA) fields; session max_power 1216 W, a real sprint
    series, summary = _summary(shared_data, "rides/Weather_XDATA_2016_02_06_13_01_22.fit")
    assert summary.records == 8078
    assert summary.distance_m == pytest.approx(59394.65, abs=10.0)
    assert summary.max_power_w == 1216.0  # 744, 997, 1216, 1211, 1183 W: kept, not a spike
    assert series.repairs == ()
    assert series.altitude_m is not None and series.latitude_deg is not None


def test_karoo_current_device(shared_data: Path):
    # MANIFEST: 34.1 km; session: 34133.2 m, avg 174 W, max 450 W, elapsed 4358 s
    series, summary = _summary(
        shared_data, "rides/Karoo-Botley_BW_Swanmore_Wickham-2025-05-09-1238.fit"
    )
    assert summary.records == 4314
    assert summary.distance_m == pytest.approx(34133.2, abs=5.0)
    assert summary.max_power_w == 450.0
    assert series.start_time.year == 2025


def test_o_synce_spikes_are_dropped(shared_data: Path):
    # MANIFEST: spikes up to 21,733 W while the session max is 446 W; 38.9 km
    series, summary = _summary(shared_data, "rides/20130717_143733.fit")
    assert summary.max_power_w == 446.0  # the device's own session maximum
    assert (
        "dropped 4 power samples above 3000 W (up to 21733 W), which no rider can produce"
        in series.repairs
    )
    assert summary.distance_m == pytest.approx(38922.0, abs=1.0)


def test_urban_biker_gpx_segments_and_power(shared_data: Path):
    # MANIFEST: power in gpxpx:PowerInWatts, 21.1 km, three track segments, ~1 Hz with jitter
    series, summary = _summary(shared_data, "rides/UrbanBiker2019-04-18_16-12.gpx")
    assert series.repairs[0] == "joined 3 track segments (1 of them empty)"
    assert summary.records == 2870
    assert np.count_nonzero(np.isfinite(series.power_w)) == 2847  # points with PowerInWatts
    assert summary.distance_m == pytest.approx(21100.0, rel=0.01)  # great-circle, no channel
    assert np.median(np.diff(series.time_s)) == pytest.approx(1.0, abs=0.01)


def test_peripedal_step_test(shared_data: Path):
    # MANIFEST: 3-minute ~20 W steps from 130 to 330 W; the last row is malformed
    series, _ = _summary(shared_data, "tests/peripedal-step-test.csv")
    assert series.repairs == ("skipped the malformed last row (line 3622)",)
    _, power_w = power_1hz(series)
    three_minute = [np.median(power_w[k : k + 180]) for k in range(0, 12 * 180, 180)]
    assert np.all(np.diff(three_minute) > 0)  # twelve rising steps
    assert 125 <= three_minute[0] <= 160 and 320 <= three_minute[-1] <= 340
    # Speed is in mph (see csv_reader): a median 18.2 mph is 8.1 m/s
    assert np.nanmedian(series.speed_mps) == pytest.approx(18.17 * 0.44704, abs=0.05)


def test_bsx_ramp_fitcsv_dump(shared_data: Path):
    # MANIFEST: FitCSVTool dump of an 80 -> 313 W ramp
    series, summary = _summary(shared_data, "tests/bsx-ramp-test-fitcsv.csv")
    assert summary.records == 2212 and summary.duration_s == 2211.0
    _, power_w = power_1hz(series)
    assert np.median(power_w[:180]) == pytest.approx(80, abs=10)
    assert np.median(power_w[-60:]) == pytest.approx(313, abs=10)
    # the dump's timestamps are Unix seconds (as FIT seconds they would fall in 2035)
    assert summary.start_time == "2015-12-27T09:39:33+00:00"
