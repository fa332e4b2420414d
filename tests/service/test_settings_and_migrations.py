"""Settings refuse unsafe secrets outside development; the migrations build the models' schema."""

from __future__ import annotations

from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from pydantic import ValidationError
from sqlalchemy import inspect, text
from sqlalchemy.exc import IntegrityError

from pacinglab.db import make_engine, upgrade_database
from pacinglab.db.migrate import alembic_config
from pacinglab.db.registry import load_models
from pacinglab.settings import DEVELOPMENT_SECRET_KEY, Settings, estimated_entropy_bits


def test_default_database_is_sqlite_in_the_data_folder(tmp_path: Path) -> None:
    settings = Settings(data_dir=tmp_path)
    assert settings.url == f"sqlite:///{tmp_path / 'pacinglab.db'}"
    assert settings.max_upload_bytes == 20_000_000
    assert settings.blob_dir == tmp_path / "blobs"


@pytest.mark.parametrize(
    ("secret", "reason"),
    [(DEVELOPMENT_SECRET_KEY, "published default"), ("short-but-not-default", "characters")],
)
def test_production_refuses_a_weak_secret(secret: str, reason: str) -> None:
    with pytest.raises(ValidationError, match=reason):
        Settings(env="production", secret_key=secret)


def test_production_needs_32_characters_and_keeps_the_secret() -> None:
    """The documented minimum is 32 characters: 32 are accepted and used as given, 31 are
    refused with the count."""
    secret = "Qm7vT2xZp9LwR4cYh8NbJ3sKd6FgU1eA"  # 32 different characters
    assert Settings(env="production", secret_key=secret).secret_key == secret
    with pytest.raises(ValidationError, match="has 31 characters; outside development it needs"):
        Settings(env="production", secret_key=secret[:-1])


@pytest.mark.parametrize(
    ("secret", "shown"),
    [
        ("k" * 48, "1 different character, about 0 bits"),
        ("x7" * 16, "2 different characters, about 32 bits"),  # 32 × log2(2)
        ("0123456789" * 4, "10 different characters, about 133 bits"),  # long enough, a run
        ("aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaab", "2 different characters, about 6 bits"),
    ],
)
def test_production_refuses_a_secret_of_little_variety(secret: str, shown: str) -> None:
    """`"k" * 48` has the length but no randomness: refused, saying how little it has and how
    to make one. Bits are length × the Shannon entropy of the character frequencies: 31 a's
    and one b give 32 · (−31/32 · log2(31/32) − 1/32 · log2(1/32)) = 6.4 bits."""
    with pytest.raises(ValidationError, match="too little variety") as refused:
        Settings(env="production", secret_key=secret)
    assert shown in str(refused.value)
    assert "secrets.token_urlsafe(48)" in str(refused.value)
    assert Settings(env="development", secret_key=secret).secret_key == secret


def test_a_random_secret_has_the_variety_production_needs() -> None:
    """The secret the documentation tells to make: 64 characters of 64 kinds, about 340 bits."""
    secret = "Vx2hQ9rLm4Tz7Kc1Nw8Jb5Pd3Fg6Ys0A-_RtEuIoHlZaSqWnMkBjCvXyDpGfUeOi"
    assert len(secret) == len(set(secret)) == 64
    assert estimated_entropy_bits(secret) == pytest.approx(64 * 6.0)
    assert Settings(env="production", secret_key=secret).secret_key == secret


def test_settings_read_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PACINGLAB_DATA_DIR", str(tmp_path))
    monkeypatch.setenv("PACINGLAB_WORKERS", "3")
    monkeypatch.setenv("PACINGLAB_MAX_UPLOAD_BYTES", "1000")
    settings = Settings()
    assert (settings.data_dir, settings.workers, settings.max_upload_bytes) == (tmp_path, 3, 1000)


def test_migrations_give_exactly_the_models_schema(settings: Settings) -> None:
    """`upgrade head` on an empty database, then autogenerate finds nothing to change."""
    upgrade_database(settings)
    upgrade_database(settings)  # a second run leaves an up-to-date database alone
    engine = make_engine(settings.url)
    metadata = load_models()
    with engine.connect() as connection:
        context = MigrationContext.configure(connection, opts={"compare_type": True})
        assert compare_metadata(context, metadata) == []
        tables = set(inspect(connection).get_table_names())
    engine.dispose()
    assert tables == set(metadata.tables) | {"alembic_version"}


def test_downgrade_removes_every_table(settings: Settings) -> None:
    upgrade_database(settings)
    command.downgrade(alembic_config(settings.url), "base")
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        assert set(inspect(connection).get_table_names()) == {"alembic_version"}
    engine.dispose()


def test_sqlite_connections_use_wal_and_foreign_keys(tmp_path: Path) -> None:
    engine = make_engine(f"sqlite:///{tmp_path / 'nested' / 'pacinglab.db'}")
    with engine.connect() as connection:
        assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert connection.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
    engine.dispose()


def test_0002_keeps_the_courses_of_0001_and_lets_a_solve_be_cancelled(settings: Settings) -> None:
    """A database of the first schema, with a course and a solve, upgraded: the course reads
    back cleaned with the default 50 m and made from its file; a solve may now be cancelled,
    and a status outside the five is still refused by the database."""
    upgrade_database(settings, revision="0001")
    engine = make_engine(settings.url)
    stamp = "2026-12-01 00:00:00+00:00"
    with engine.begin() as connection:
        connection.execute(
            text(
                "INSERT INTO users (id, email, password_hash, role, created_at) "
                "VALUES (1, 'c@example.org', 'x', 'coach', :t)"
            ),
            {"t": stamp},
        )
        connection.execute(
            text("INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)"),
            {"t": stamp},
        )
        connection.execute(
            text(
                "INSERT INTO courses (id, owner_id, name, filename, blob_sha256, length_m, "
                "climbing_m, summary, profile, created_at) "
                "VALUES (1, 1, 'c', 'c.csv', 'ab', 1000, 10, '{}', '{}', :t)"
            ),
            {"t": stamp},
        )
        connection.execute(
            text(
                "INSERT INTO athletes (id, coach_id, name, profile, created_at, updated_at) "
                "VALUES (1, 1, 'a', '{}', :t, :t)"
            ),
            {"t": stamp},
        )
        connection.execute(
            text(
                "INSERT INTO solves (id, athlete_id, course_id, options, athlete_profile, "
                "progress, status, created_at) VALUES (1, 1, 1, '{}', '{}', 0, 'running', :t)"
            ),
            {"t": stamp},
        )
    engine.dispose()
    upgrade_database(settings)
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        course = connection.execute(text("SELECT smoothing_m, version_of_id FROM courses"))
        assert course.one() == (50.0, None)
        cancelled = connection.execute(text("UPDATE solves SET status = 'cancelled' WHERE id = 1"))
        assert cancelled.rowcount == 1
    with pytest.raises(IntegrityError), engine.begin() as connection:
        connection.execute(text("UPDATE solves SET status = 'stopped' WHERE id = 1"))
    engine.dispose()
