"""The typed time series every reader returns, and the 1 Hz resampling the analyses use."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime

import numpy as np

PAUSE_S = 5.0
"""A recording step longer than this (s) is a pause: the recorder stopped. The readers report
pauses; the replay and the ride comparison count them in neither time nor plan."""


@dataclass(frozen=True)
class ActivitySeries:
    """One recording, samples sorted by strictly increasing elapsed time.

    `time_s` is elapsed seconds from the first record (so it starts at 0.0). Optional channels
    are None when the file has none of them; within a channel, a missing sample is NaN.
    `repairs` lists, in a person's words, what the reader changed to make the file usable
    (spikes dropped, duplicate timestamps removed, a malformed last row skipped, gaps found).
    """

    time_s: np.ndarray
    power_w: np.ndarray | None
    source_format: str
    speed_mps: np.ndarray | None = None
    distance_m: np.ndarray | None = None
    cadence_rpm: np.ndarray | None = None
    heart_rate_bpm: np.ndarray | None = None
    latitude_deg: np.ndarray | None = None
    longitude_deg: np.ndarray | None = None
    altitude_m: np.ndarray | None = None
    start_time: datetime | None = None
    repairs: tuple[str, ...] = field(default_factory=tuple)

    @property
    def duration_s(self) -> float:
        """Elapsed time from the first to the last record."""
        return float(self.time_s[-1] - self.time_s[0]) if self.time_s.size else 0.0


def power_1hz(series: ActivitySeries) -> tuple[np.ndarray, np.ndarray]:
    """Power on a 1 Hz elapsed-time grid from the first record: (time_s, power_w).

    Second k holds the sample recorded at elapsed time t with k <= t < k + 1 (the last one if
    several); seconds with no sample (pauses, dropouts) and NaN samples count as 0 W, because
    the athlete produced no recorded work then while recovery goes on.
    """
    if series.power_w is None or series.time_s.size == 0:
        raise ValueError("series has no power channel")
    seconds = np.floor(series.time_s - series.time_s[0]).astype(np.int64)
    n = int(seconds[-1]) + 1
    power = np.zeros(n)
    values = np.nan_to_num(series.power_w, nan=0.0)
    power[seconds] = values  # later samples in the same second overwrite earlier ones
    return np.arange(n, dtype=float), power
