"""A fresh database per test: a SQLite file in tmp_path, and a PostgreSQL schema where a server
is reachable (`PACINGLAB_TEST_POSTGRES_URL`, default
`postgresql+psycopg://postgres@127.0.0.1:5432/test`), dropped afterwards; the PostgreSQL run is
skipped, with the reason, when that server cannot be reached. Conftests import `database_url`.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import pytest
from sqlalchemy import create_engine, text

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
    with postgres_schema() as (_, url):
        yield url


@contextmanager
def postgres_schema() -> Iterator[tuple[str, str]]:
    """A PostgreSQL schema of its own, dropped at the end: its name and the URL whose
    `search_path` is it (more query parameters join it with `&`). Skips, with the reason,
    where no server is reachable."""
    reason = _postgres_unreachable()
    if reason is not None:
        pytest.skip(reason)
    schema = f"test_{uuid.uuid4().hex[:16]}"
    admin = create_engine(POSTGRES_URL)
    with admin.begin() as connection:
        connection.execute(text(f'CREATE SCHEMA "{schema}"'))
    separator = "&" if "?" in POSTGRES_URL else "?"
    try:
        yield schema, f"{POSTGRES_URL}{separator}options=-csearch_path%3D{schema}"
    finally:
        with admin.begin() as connection:
            connection.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))
        admin.dispose()


class MigratedTemplates:
    """Databases already at the newest migration, made once per test run and copied for each
    test that needs one: Alembic runs twice per run, not twice per test. SQLite: a file
    migrated once, copied with SQLite's backup API. PostgreSQL: a database migrated once, each
    test's a `CREATE DATABASE … TEMPLATE` of it (dropped after); where the server's role may
    not create databases, an empty schema instead, which the application migrates itself."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._sqlite: Path | None = None
        self._postgres: str | None = None
        self._postgres_refused: str | None = None

    def sqlite_file(self) -> Path:
        if self._sqlite is None:
            path = self.folder / "template.db"
            _migrate(f"sqlite:///{path}", self.folder)
            self._sqlite = path
        return self._sqlite

    def sqlite_copy(self, path: Path) -> str:
        """The URL of a migrated SQLite file at `path`."""
        import sqlite3

        source, target = sqlite3.connect(self.sqlite_file()), sqlite3.connect(path)
        try:
            source.backup(target)
        finally:
            source.close()
            target.close()
        return f"sqlite:///{path}"

    def _postgres_template(self) -> str | None:
        """The name of the migrated template database; None where none can be made."""
        if self._postgres is None and self._postgres_refused is None:
            name = f"pacinglab_template_{uuid.uuid4().hex[:12]}"
            try:
                _admin_statement(f'CREATE DATABASE "{name}"')
            except Exception as error:  # no CREATEDB: fall back to schemas
                self._postgres_refused = type(error).__name__
                return None
            _migrate(_database_url(name), self.folder)
            self._postgres = name
        return self._postgres

    @contextmanager
    def postgres_copy(self) -> Iterator[str]:
        """The URL of a migrated PostgreSQL database of its own, dropped at the end."""
        reason = _postgres_unreachable()
        if reason is not None:
            pytest.skip(reason)
        template = self._postgres_template()
        if template is None:
            with postgres_schema() as (_, url):
                yield url
            return
        name = f"test_{uuid.uuid4().hex[:16]}"
        _admin_statement(f'CREATE DATABASE "{name}" TEMPLATE "{template}"')
        try:
            yield _database_url(name)
        finally:
            _admin_statement(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    def close(self) -> None:
        if self._postgres is not None:
            _admin_statement(f'DROP DATABASE IF EXISTS "{self._postgres}" WITH (FORCE)')


def _database_url(name: str) -> str:
    from sqlalchemy.engine import make_url

    return make_url(POSTGRES_URL).set(database=name).render_as_string(hide_password=False)


def _admin_statement(statement: str) -> None:
    """Run a statement outside a transaction (CREATE and DROP DATABASE) on the server."""
    admin = create_engine(POSTGRES_URL, isolation_level="AUTOCOMMIT")
    try:
        with admin.connect() as connection:
            connection.execute(text(statement))
    finally:
        admin.dispose()


def _migrate(url: str, folder: Path) -> None:
    from pacinglab.db.migrate import upgrade_database
    from pacinglab.settings import Settings

    upgrade_database(Settings(database_url=url, data_dir=folder / "data"))


@pytest.fixture(scope="session")
def database_templates(tmp_path_factory: pytest.TempPathFactory) -> Iterator[MigratedTemplates]:
    """The run's migrated template databases (`MigratedTemplates`), made when first asked for."""
    templates = MigratedTemplates(tmp_path_factory.mktemp("database-templates"))
    yield templates
    templates.close()


def migrated_copy(kind: str, tmp_path: Path, templates: MigratedTemplates) -> Iterator[str]:
    """The URL of a database of its own at the newest migration, `kind` "sqlite" (a file in
    `tmp_path`) or "postgresql" (a database dropped afterwards): copies of the run's
    templates. A generator for a fixture to `yield from`, so that the fixture keeps its own
    `params` (and a module's indirect parametrisation of them)."""
    if kind == "sqlite":
        yield templates.sqlite_copy(tmp_path / "pacinglab.db")
        return
    with templates.postgres_copy() as url:
        yield url
