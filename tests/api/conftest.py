"""Fixtures of the HTTP tests: the real application on a fresh, migrated database per test.

Every test that takes `client` runs twice: on a new SQLite file in its own tmp_path, and on a
new schema of the PostgreSQL at `PACINGLAB_TEST_POSTGRES_URL` (default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run
is skipped, with the reason, when that server cannot be reached. The application runs its own
lifespan: the migrations, then the job runtime with the embedded thread queue.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

from pacinglab.api import create_app
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

from databases import database_url

__all__ = ["database_url"]  # the shared fixture, re-exported for this folder's tests

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

MAX_UPLOAD_BYTES = 200_000
"""The upload limit of the tests' service: well above their files (a 3MT FIT is about 2 kB)."""


@pytest.fixture
def settings(database_url: str, tmp_path: Path) -> Settings:
    """Settings of a development service on `database_url`, its files in tmp_path."""
    return Settings(
        env="development",
        database_url=database_url,
        data_dir=tmp_path / "data",
        workers=2,
        max_upload_bytes=MAX_UPLOAD_BYTES,
    )


@pytest.fixture
def client(settings: Settings) -> Iterator[TestClient]:
    """A client of the running application (its jobs run on the embedded thread queue)."""
    with TestClient(create_app(settings)) as test_client:
        yield test_client


@pytest.fixture
def runtime(client: TestClient) -> Runtime:
    """The running application's engine, sessions, blob folder and job queue."""
    return client.app.state.runtime


@pytest.fixture
def recorded_client(settings: Settings) -> Iterator[tuple[TestClient, RecordingJobQueue]]:
    """A client of an application whose job queue only records jobs: everything stays queued."""
    queue = RecordingJobQueue()
    with TestClient(create_app(settings, job_queue=queue)) as test_client:
        yield test_client, queue
