"""Fixtures of the service tests: a fresh database per test, migrated by the real migrations.

Every test that takes `database_url` runs twice: on a new SQLite file in its own tmp_path, and
on a new schema of the PostgreSQL at `PACINGLAB_TEST_POSTGRES_URL` (default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run
is skipped, with the reason, when that server cannot be reached.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from sqlalchemy.orm import Session

from pacinglab.blobs import BlobStore
from pacinglab.db import upgrade_database
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.runtime import Runtime, start_runtime
from pacinglab.settings import Settings
from pacinglab.users.models import User

from support.databases import database_url
from support.service import make_user

__all__ = ["database_url"]  # the shared fixture, re-exported for this folder's tests


@pytest.fixture
def settings(database_url: str, tmp_path: Path) -> Settings:
    """Settings of a service whose database is `database_url` and data folder is in tmp_path."""
    return Settings(
        env="development", database_url=database_url, data_dir=tmp_path / "data", workers=2
    )


@pytest.fixture
def runtime(settings: Settings) -> Iterator[Runtime]:
    """A migrated database and a running thread job queue."""
    upgrade_database(settings)
    running = start_runtime(settings)
    try:
        yield running
    finally:
        running.close()


@pytest.fixture
def recorded_runtime(settings: Settings) -> Iterator[tuple[Runtime, RecordingJobQueue]]:
    """A migrated database whose job queue only records the jobs enqueued."""
    upgrade_database(settings)
    queue = RecordingJobQueue()
    running = start_runtime(settings, job_queue=queue)
    try:
        yield running, queue
    finally:
        running.close()


@pytest.fixture
def db_session(runtime: Runtime) -> Iterator[Session]:
    """A session of the test's database (the test commits where it means to)."""
    with runtime.session_factory() as session:
        yield session


@pytest.fixture
def blob_store(runtime: Runtime) -> BlobStore:
    return runtime.blob_store


@pytest.fixture
def coach(db_session: Session) -> User:
    return make_user(db_session, "coach@example.org")


@pytest.fixture
def other_coach(db_session: Session) -> User:
    return make_user(db_session, "other.coach@example.org")
