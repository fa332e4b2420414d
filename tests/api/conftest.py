"""Fixtures of the HTTP tests: the real application on a fresh, migrated database per test.

Every test that takes `client` runs twice: on a SQLite file of its own in its tmp_path, and on
a PostgreSQL database of its own on the server at `PACINGLAB_TEST_POSTGRES_URL` (default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run
is skipped, with the reason, when that server cannot be reached. Both are copies of databases
migrated once per run (`support.databases.MigratedTemplates`). The application runs its own
lifespan: the migrations (nothing left to do), then the job runtime with the embedded thread
queue.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from pacinglab.api import create_app
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

from support.api import MAX_UPLOAD_BYTES, TestClient
from support.databases import MigratedTemplates, database_templates, migrated_copy

__all__ = ["database_templates"]  # the shared fixture, re-exported for this folder's tests


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(
    request: pytest.FixtureRequest, tmp_path: Path, database_templates: MigratedTemplates
) -> Iterator[str]:
    """This folder's tests' database, a migrated copy (`support.databases.migrated_copy`): a SQLite
    file, or a PostgreSQL database (skipped, with the reason, where none is reachable)."""
    yield from migrated_copy(request.param, tmp_path, database_templates)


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
