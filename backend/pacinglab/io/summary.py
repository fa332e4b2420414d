"""A short factual summary of one recording, as `pacinglab info FILE` prints it."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from pacinglab.io.series import ActivitySeries, power_1hz

PAUSE_MIN_S = 5.0  # gaps longer than this are not recorded time
EARTH_RADIUS_M = 6_371_000.0


@dataclass(frozen=True)
class ActivitySummary:
    """What a recording holds.

    `duration_s` is elapsed time, first to last record. `recorded_s` sums the steps between
    records of at most 5 s, so pauses longer than that are left out. Two mean powers:
    `mean_power_recorded_w` over the recorded power samples (missing ones left out), and
    `mean_power_elapsed_w` over the 1 Hz elapsed grid of `power_1hz`, where pauses and missing
    samples count as 0 W. `work_kj` is the sum over that grid (1 s per value). `distance_m`
    is the recorded distance channel's last minus first value, or without one the great-circle
    length of the positions; None when the file has neither.
    """

    source_format: str
    start_time: str | None
    duration_s: float
    records: int
    recorded_s: float
    mean_power_recorded_w: float | None
    mean_power_elapsed_w: float | None
    max_power_w: float | None
    work_kj: float | None
    distance_m: float | None
    mean_heart_rate_bpm: float | None
    max_heart_rate_bpm: float | None
    repairs: tuple[str, ...]

    def to_dict(self) -> dict[str, object]:
        """Plain JSON-ready values (repairs as a list)."""
        values = dataclasses.asdict(self)
        values["repairs"] = list(self.repairs)
        return values


def summarise_activity(series: ActivitySeries) -> ActivitySummary:
    """Summarise a series returned by `read_activity`."""
    steps = np.diff(series.time_s)
    recorded_s = float(steps[steps <= PAUSE_MIN_S].sum())

    mean_recorded = mean_elapsed = max_power = work_kj = None
    if series.power_w is not None and np.isfinite(series.power_w).any():
        mean_recorded = float(np.nanmean(series.power_w))
        max_power = float(np.nanmax(series.power_w))
        _, grid_w = power_1hz(series)
        mean_elapsed = float(grid_w.mean())
        work_kj = float(grid_w.sum() / 1000.0)

    mean_hr = max_hr = None
    if series.heart_rate_bpm is not None and np.isfinite(series.heart_rate_bpm).any():
        mean_hr = float(np.nanmean(series.heart_rate_bpm))
        max_hr = float(np.nanmax(series.heart_rate_bpm))

    return ActivitySummary(
        source_format=series.source_format,
        start_time=series.start_time.isoformat() if series.start_time else None,
        duration_s=series.duration_s,
        records=int(series.time_s.size),
        recorded_s=recorded_s,
        mean_power_recorded_w=mean_recorded,
        mean_power_elapsed_w=mean_elapsed,
        max_power_w=max_power,
        work_kj=work_kj,
        distance_m=_distance_m(series),
        mean_heart_rate_bpm=mean_hr,
        max_heart_rate_bpm=max_hr,
        repairs=series.repairs,
    )


def _distance_m(series: ActivitySeries) -> float | None:
    """Recorded distance covered, else the haversine length of the track, else None."""
    if series.distance_m is not None:
        finite = series.distance_m[np.isfinite(series.distance_m)]
        if finite.size:
            return float(finite[-1] - finite[0])
    if series.latitude_deg is None or series.longitude_deg is None:
        return None
    valid = np.isfinite(series.latitude_deg) & np.isfinite(series.longitude_deg)
    if np.count_nonzero(valid) < 2:
        return None
    lat = np.radians(series.latitude_deg[valid])
    lon = np.radians(series.longitude_deg[valid])
    half_chord = (
        np.sin(np.diff(lat) / 2) ** 2
        + np.cos(lat[:-1]) * np.cos(lat[1:]) * np.sin(np.diff(lon) / 2) ** 2
    )
    return float(2 * EARTH_RADIUS_M * np.arcsin(np.sqrt(half_chord)).sum())
