"""Readers for activity files (FIT, TCX, GPX, CSV): pure Python, no web or database imports."""

from pacinglab.io.activity import read_activity, read_activity_bytes
from pacinglab.io.series import ActivitySeries, power_1hz
from pacinglab.io.summary import ActivitySummary, summarise_activity

__all__ = [
    "ActivitySeries",
    "ActivitySummary",
    "power_1hz",
    "read_activity",
    "read_activity_bytes",
    "summarise_activity",
]
