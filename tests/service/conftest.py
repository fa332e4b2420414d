"""Fixtures of the service tests: a fresh database per test, migrated by the real migrations.

Every test that takes `database_url` runs twice: on a new SQLite file in its own tmp_path, and
on a new schema of the PostgreSQL at `PACINGLAB_TEST_POSTGRES_URL` (default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run
is skipped, with the reason, when that server cannot be reached.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.orm import Session

from pacinglab.blobs import BlobStore
from pacinglab.db import upgrade_database
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.runtime import Runtime, start_runtime
from pacinglab.settings import Settings
from pacinglab.users.models import User
from service.service_setup import make_user

POSTGRES_URL = os.environ.get(
    "PACINGLAB_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)


@cache
def _postgres_unreachable() -> str | None:
    """Why PostgreSQL cannot be used, or None when it can."""
    try:
        engine = create_engine(POSTGRES_URL, connect_args={"connect_timeout": 3})
        with engine.connect() as connection:
            connection.execute(text("SELECT 1"))
        engine.dispose()
    except Exception as error:
        return f"PostgreSQL at {POSTGRES_URL} is not reachable ({type(error).__name__})"
    return None


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[str]:
    """The URL of an empty database of its own: a SQLite file, or a PostgreSQL schema."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'pacinglab.db'}"
        return
    reason = _postgres_unreachable()
    if reason is not None:
        pytest.skip(reason)
    schema = f"test_{uuid.uuid4().hex[:16]}"
    admin = create_engine(POSTGRES_URL)
    with admin.begin() as connection:
        connection.execute(text(f'CREATE SCHEMA "{schema}"'))
    separator = "&" if "?" in POSTGRES_URL else "?"
    try:
        yield f"{POSTGRES_URL}{separator}options=-csearch_path%3D{schema}"
    finally:
        with admin.begin() as connection:
            connection.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))
        admin.dispose()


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
