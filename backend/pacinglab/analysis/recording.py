"""A recorded ride on a course: each sample's distance along it, and the recorder's pauses."""

from __future__ import annotations

import numpy as np

from pacinglab.errors import InputError
from pacinglab.io.series import ActivitySeries
from pacinglab.physics.course import geodesic_steps

PAUSE_S = 5.0
"""A recording step longer than this (s) is a pause: it counts in neither time nor plan."""


def distance_along(series: ActivitySeries, length_m: float) -> np.ndarray:
    """Each sample's distance along the course, scaled to the course's length.

    From the positions when the ride has them (the course is drawn from them), else from the
    device's distance channel. Missing values are carried forward; the result never decreases.
    """
    if series.latitude_deg is not None and series.longitude_deg is not None:
        latitude = carried_forward(series.latitude_deg)
        longitude = carried_forward(series.longitude_deg)
        _, step_m = geodesic_steps(latitude, longitude)
        along = np.concatenate(([0.0], np.cumsum(np.nan_to_num(step_m))))
    elif series.distance_m is not None:
        along = carried_forward(series.distance_m)
        along = np.maximum.accumulate(np.nan_to_num(along - along[np.isfinite(along)][0]))
    else:
        raise InputError("the ride has neither positions nor distance, so it cannot be replayed")
    if along[-1] <= 0:
        raise InputError("the ride does not move: its distance never grows")
    return along * (length_m / along[-1])


def carried_forward(values: np.ndarray) -> np.ndarray:
    """NaNs replaced by the last value before them (the first value fills a leading gap)."""
    values = np.asarray(values, dtype=float)
    known = np.isfinite(values)
    if not known.any():
        return values
    index = np.where(known, np.arange(values.size), 0)
    np.maximum.accumulate(index, out=index)
    filled = values[index]
    filled[: int(np.argmax(known))] = values[known][0]
    return filled
