"""A course past a bound is a 422 naming it, and nothing is stored (the 44-byte course of the
hostile-input probe got no answer in 300 s while the server grew to 15 GB)."""

from __future__ import annotations

import time

import pytest

from pacinglab.jobs.runtime import Runtime

from support.api import API, make_person


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (b"distance_m,elevation_m\n0,0\n1000000000,0\n", "a course may be at most 1,000 km"),
        (b"distance_m,elevation_m\n0,0\n10000000,0\n", "a course may be at most 1,000 km"),
        (b"distance_m,elevation_m\n0,0\n5000,1\n25000,0\n", "at most 10 km between points"),
    ],
)
def test_a_course_past_a_bound_is_refused_at_once(client, runtime: Runtime, data, words) -> None:
    coach = make_person(runtime, "coach@example.org")
    started = time.monotonic()
    refused = client.post(
        f"{API}/courses", files={"file": ("far.csv", data, "text/csv")}, headers=coach.headers
    )
    assert time.monotonic() - started < 10.0
    assert refused.status_code == 422, refused.text
    assert words in refused.json()["detail"]
    assert refused.json()["detail"].startswith("far.csv ")
    assert client.get(f"{API}/courses", headers=coach.headers).json()["total"] == 0
