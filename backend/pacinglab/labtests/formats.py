"""A quick check that an upload is a readable activity file with power, made when it arrives.

The fit itself runs in the job queue; reading the file first answers a wrong or damaged file
at once (the same message the job would store), so no test row is made for it.
"""

from __future__ import annotations

from pacinglab.io import read_activity_bytes


def check_activity_file(data: bytes, filename: str) -> None:
    """InputError, naming the file and what is wrong, unless it reads as an activity with
    power (FIT, TCX, GPX or CSV)."""
    read_activity_bytes(data, filename)
