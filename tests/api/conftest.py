"""Fixtures of the HTTP tests: the real application on a fresh, migrated database per test.

Every test that takes `client` runs twice: on a new SQLite file in its own tmp_path, and on a
new schema of the PostgreSQL at `PACINGLAB_TEST_POSTGRES_URL` (default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run
is skipped, with the reason, when that server cannot be reached. The application runs its own
lifespan: the migrations, then the job runtime with the embedded thread queue.
"""

from __future__ import annotations

import os
import uuid
import warnings
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text

from pacinglab.api import create_app
from pacinglab.jobs.queue import RecordingJobQueue
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

POSTGRES_URL = os.environ.get(
    "PACINGLAB_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)
MAX_UPLOAD_BYTES = 200_000
"""The upload limit of the tests' service: well above their files (a 3MT FIT is about 2 kB)."""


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
