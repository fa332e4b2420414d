"""An upload holds the embedded SQLite database's write lock for a moment, not while it reads.

SQLite has one writer at a time, and a writer that waits longer than the busy timeout is
answered 503 `database-busy`: one of four 19 MB ride CSVs at once was, after 32 s, while the
others' requests held the lock through their reading and rendering. Now a file is read, checked
and its stored form rendered before the write transaction begins, and that transaction only
writes rows. Measured here from outside: while a 3 MB course and a 3 MB ride are uploaded, a
connection of the test's own tries to take the write lock (`BEGIN IMMEDIATE`, no wait) every
few milliseconds; the longest time it is kept out must be a small part of the upload's time.
benchmarks/bench_upload_memory.py measures eight 19 MB uploads at once.
"""

from __future__ import annotations

import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import pytest

from pacinglab.settings import Settings

from support.api import API, add_athlete, make_person, upload_test
from support.faults import course_csv, ride_csv

pytestmark = pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)

# the longest wait for the write lock, as a part of the upload's time: 2 % now; 20 % for the
# course when its profile was rendered inside the transaction
HELD_PART = 0.1
POLL_S = 0.002


@pytest.fixture
def settings(database_url: str, tmp_path) -> Settings:
    """The folder's development settings with the default upload limit (20 MB)."""
    return Settings(env="development", database_url=database_url, data_dir=tmp_path / "data")


def another_writer_gets_the_lock(connection: sqlite3.Connection) -> bool:
    """Whether the test's own connection takes SQLite's write lock without waiting."""
    try:
        connection.execute("BEGIN IMMEDIATE")
    except sqlite3.OperationalError as error:
        assert "locked" in str(error), error
        return False
    connection.rollback()
    return True


@contextmanager
def longest_lockout(settings: Settings) -> Iterator[list[float]]:
    """The longest time, s, another writer is kept from the lock while the block runs."""
    longest = [0.0]
    done = threading.Event()
    connection = sqlite3.connect(
        settings.url.removeprefix("sqlite:///"), timeout=0, check_same_thread=False
    )

    def watch() -> None:
        locked_since = None
        while not done.is_set():
            now = time.perf_counter()
            if another_writer_gets_the_lock(connection):
                locked_since = None
            else:
                locked_since = now if locked_since is None else locked_since
                longest[0] = max(longest[0], now - locked_since)
            time.sleep(POLL_S)

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        yield longest
    finally:
        done.set()
        watcher.join()
        connection.close()


def timed(send: Callable[[], object]) -> tuple[object, float]:
    started = time.perf_counter()
    answer = send()
    return answer, time.perf_counter() - started


def test_a_course_upload_keeps_the_write_lock_for_a_moment(client, settings: Settings) -> None:
    coach = make_person(client.app.state.runtime, "coach@example.org")
    data = course_csv(0)
    with longest_lockout(settings) as longest:
        answer, seconds = timed(
            lambda: client.post(
                f"{API}/courses", files={"file": ("loop.csv", data)}, headers=coach.headers
            )
        )
    assert answer.status_code == 201, answer.text
    print(f"course of {len(data) / 1e6:.1f} MB: {seconds:.2f} s, lock held {longest[0]:.3f} s")
    assert longest[0] <= HELD_PART * seconds


def test_a_ride_upload_keeps_the_write_lock_for_a_moment(client, settings: Settings) -> None:
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id = add_athlete(client, coach)
    data = ride_csv(0)
    with longest_lockout(settings) as longest:
        answer, seconds = timed(
            lambda: upload_test(client, athlete_id, "ride.csv", data, coach.headers, "ride")
        )
    assert answer.status_code == 202, answer.text
    print(f"ride of {len(data) / 1e6:.1f} MB: {seconds:.2f} s, lock held {longest[0]:.3f} s")
    assert longest[0] <= HELD_PART * seconds
