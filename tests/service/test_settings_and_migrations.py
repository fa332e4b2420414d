"""Settings refuse unsafe secrets outside development; the migrations build the models' schema."""

from __future__ import annotations

import re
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


@pytest.mark.parametrize(
    ("variable", "proxies"),
    [
        ("", ()),  # the default: no proxy, the connecting address is the client's
        ("127.0.0.1", ("127.0.0.1",)),
        (" 127.0.0.1 , ::1,", ("127.0.0.1", "::1")),  # spaces and an empty entry skipped
        ("10.0.0.0/8,0:0:0:0:0:0:0:1,127.0.0.1", ("10.0.0.0/8", "::1", "127.0.0.1")),
        ("*", ("*",)),
    ],
)
def test_trusted_proxies_are_read_from_a_comma_separated_variable(
    monkeypatch: pytest.MonkeyPatch, variable: str, proxies: tuple[str, ...]
) -> None:
    """Each entry written as uvicorn's `forwarded_allow_ips` compares it: an IPv6 address in
    its short form (0:0:0:0:0:0:0:1 is ::1), a network as a network."""
    monkeypatch.setenv("PACINGLAB_TRUSTED_PROXIES", variable)
    assert Settings().trusted_proxies == proxies


def test_no_proxy_is_trusted_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PACINGLAB_TRUSTED_PROXIES", raising=False)
    assert Settings().trusted_proxies == ()


@pytest.mark.parametrize(
    ("variable", "said"),
    [
        ("localhost", "'localhost' is not an IP address or network"),
        ("127.0.0.1,proxy.internal", "'proxy.internal' is not an IP address or network"),
        ("300.1.2.3", "'300.1.2.3' is not an IP address"),
        ("10.0.0.7/8", "'10.0.0.7/8' has bits set past its /8 prefix; write the network as "
         "10.0.0.0/8"),
        ("*,10.0.0.1", "'*' trusts every peer, so it cannot stand beside other entries "
         "(10.0.0.1)"),
    ],
)  # fmt: skip
def test_a_malformed_trusted_proxy_is_refused_naming_it(
    monkeypatch: pytest.MonkeyPatch, variable: str, said: str
) -> None:
    """uvicorn would keep 'localhost' or '10.0.0.7/8' as a name no peer's address equals and
    trust nobody by it, silently; the settings refuse it at start-up instead."""
    monkeypatch.setenv("PACINGLAB_TRUSTED_PROXIES", variable)
    with pytest.raises(ValidationError, match=re.escape(said)):
        Settings()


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


STAMP = "2026-12-01 00:00:00+00:00"
ROWS_0007 = {
    "users": "INSERT INTO users (email, password_hash, role, created_at) "
    "VALUES ('u' || :n || '@example.org', 'x', 'coach', :t)",
    "api_tokens": "INSERT INTO api_tokens (user_id, name, token_hash, created_at, revoked) "
    "VALUES (1, 'ci', 'token' || :n, :t, false)",
    "browser_sessions": "INSERT INTO browser_sessions "
    "(user_id, id_hash, csrf_token, created_at, expires_at) VALUES (1, 's' || :n, 'c', :t, :t)",
    "athletes": "INSERT INTO athletes (coach_id, name, profile, created_at, updated_at) "
    "VALUES (1, 'a' || :n, '{}', :t, :t)",
    "courses": "INSERT INTO courses (owner_id, name, filename, blob_sha256, length_m, "
    "climbing_m, summary, profile, created_at) "
    "VALUES (1, 'c' || :n, 'c.csv', 'ab', 1000, 10, '{}', '{}', :t)",
    "lab_tests": "INSERT INTO lab_tests (athlete_id, kind, filename, blob_sha256, status, "
    "warnings, created_at) VALUES (1, '3mt', 't' || :n, 'ab', 'done', '[]', :t)",
    "athlete_parameter_history": "INSERT INTO athlete_parameter_history "
    "(athlete_id, key, value, source, lab_test_id, created_at) "
    "VALUES (1, 'cp_w', :n, 'lab_test', 1, :t)",
    "athlete_invitations": "INSERT INTO athlete_invitations "
    "(athlete_id, email, token_hash, created_at, expires_at) "
    "VALUES (1, 'a@example.org', 'i' || :n, :t, :t)",
    "solves": "INSERT INTO solves (athlete_id, course_id, options, athlete_profile, progress, "
    "status, created_at) VALUES (1, 1, '{}', '{}', 0, 'queued', :t)",
    "whatif_runs": "INSERT INTO whatif_runs (athlete_id, course_id, options, vary, "
    "athlete_profile, progress, rows_done, rows_total, status, created_at) "
    "VALUES (1, 1, '{}', '[]', '{}', 0, 0, 1, 'queued', :t)",
}
"""A row of each table with an integer id, as schema 0007 has it (no id given: the database
gives it), in an order that makes each row's parents first: users 1, athletes 1, courses 1 and
lab test 1 are the parents of the others."""


def _add_row(connection, table: str, n: int) -> int:
    """Add a row to `table` (values made distinct by `n`); its id."""
    connection.execute(text(ROWS_0007[table]), {"n": str(n), "t": STAMP})
    return connection.execute(text(f"SELECT max(id) FROM {table}")).scalar_one()


def _schema_of(connection, table: str) -> dict:
    """What a table is, as reflected: columns, foreign keys, indexes, unique and check
    constraints (the primary key is `id` throughout)."""
    inspector = inspect(connection)
    return {
        "columns": [
            (c["name"], str(c["type"]), c["nullable"], c["default"])
            for c in inspector.get_columns(table)
        ],
        "foreign_keys": sorted(
            (
                fk["name"],
                tuple(fk["constrained_columns"]),
                fk["referred_table"],
                tuple(fk["referred_columns"]),
                fk["options"].get("ondelete"),
            )
            for fk in inspector.get_foreign_keys(table)
        ),
        "indexes": sorted(
            (ix["name"], tuple(ix["column_names"]), bool(ix["unique"]))
            for ix in inspector.get_indexes(table)
        ),
        "unique": sorted(
            (uq["name"], tuple(uq["column_names"]))
            for uq in inspector.get_unique_constraints(table)
        ),
        "checks": sorted(
            (ck["name"], ck["sqltext"]) for ck in inspector.get_check_constraints(table)
        ),
        "primary_key": inspector.get_pk_constraint(table)["constrained_columns"],
    }


def test_0008_keeps_every_row_and_never_gives_an_id_again(settings: Settings) -> None:
    """A database of schema 0007 with rows 1, 2 and 3 in every table with an integer id,
    upgraded: every row, column, index, constraint and foreign key is there as before; the next
    row of each table is 4, and once 4 is deleted the next is 5 (on SQLite the upgrade seeds
    `sqlite_sequence` with the largest id, 3). The foreign keys still act on the rebuilt
    tables: deleting lab test 1 clears it in the history (ON DELETE SET NULL), deleting user 1
    deletes their athletes and courses (ON DELETE CASCADE). The downgrade keeps the rows and
    gives back the tables of 0007."""
    upgrade_database(settings, revision="0007_whatif_runs")
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        connection.execute(
            text("INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)"),
            {"t": STAMP},
        )
        for table in ROWS_0007:
            assert [_add_row(connection, table, n) for n in (1, 2, 3)] == [1, 2, 3]
    with engine.connect() as connection:
        rows = {
            table: connection.execute(text(f"SELECT * FROM {table} ORDER BY id")).all()
            for table in ROWS_0007
        }
        schemas = {table: _schema_of(connection, table) for table in ROWS_0007}
    engine.dispose()

    upgrade_database(settings, revision="0008_ids_never_reused")
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        for table in ROWS_0007:
            kept = connection.execute(text(f"SELECT * FROM {table} ORDER BY id")).all()
            assert kept == rows[table], table
            assert _schema_of(connection, table) == schemas[table], table
        if connection.dialect.name == "sqlite":
            assert connection.exec_driver_sql("PRAGMA foreign_key_check").all() == []
    with engine.begin() as connection:
        for table in ROWS_0007:
            assert _add_row(connection, table, 4) == 4, table
            connection.execute(text(f"DELETE FROM {table} WHERE id = 4"))
            assert _add_row(connection, table, 5) == 5, table
    with engine.begin() as connection:
        connection.execute(text("DELETE FROM lab_tests WHERE id = 1"))
        cleared = text("SELECT count(*) FROM athlete_parameter_history WHERE lab_test_id IS NULL")
        assert connection.execute(cleared).scalar_one() == 4
        connection.execute(text("DELETE FROM users WHERE id = 1"))
        assert connection.execute(text("SELECT count(*) FROM athletes")).scalar_one() == 0
        assert connection.execute(text("SELECT count(*) FROM courses")).scalar_one() == 0
        rows = {
            table: connection.execute(text(f"SELECT * FROM {table} ORDER BY id")).all()
            for table in ROWS_0007
        }
    engine.dispose()

    command.downgrade(alembic_config(settings.url), "0007_whatif_runs")
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        for table in ROWS_0007:
            kept = connection.execute(text(f"SELECT * FROM {table} ORDER BY id")).all()
            assert kept == rows[table], table
            assert _schema_of(connection, table) == schemas[table], table
    engine.dispose()


HISTORY_0008 = [
    (1, "cp_w", 300.0, "manual", None),
    (1, "cda_m2", 0.25, "manual", None),
    (1, "mass_kg", 70.0, "manual", None),
    (1, "crr", 0.004, "manual", None),
    (1, "p_get_w", None, "manual", None),
    (1, "cda_m2", 0.32, "manual", None),
    (1, "cp_w", 310.0, "lab_test", 1),
    (2, "mass_kg", 70.0, "manual", None),
]
"""History entries as adding athletes 1 and 2 recorded them before 0009 (every number by hand):
athlete 1 given cp_w 300 W and CdA 0.25 m², rider mass and Crr their defaults (70 kg, 0.004)
and no P_GET; later CdA 0.32 m² by hand and CP from lab test 1."""


def test_0009_marks_the_values_an_athlete_was_added_without_as_defaults(
    settings: Settings,
) -> None:
    """Upgraded, the first entries whose value is the default (mass, Crr) and the one without a
    value (P_GET) say `default`; the values given (CP, CdA 0.25), the later CdA by hand (it
    may have been typed) and the lab test's stay. The copy of the table keeps the largest id it
    gave: entry 8, deleted with athlete 2, is not given again."""
    upgrade_database(settings, revision="0008_ids_never_reused")
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        connection.execute(
            text("INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)"),
            {"t": STAMP},
        )
        for table in ("users", "athletes", "athletes", "lab_tests"):
            _add_row(connection, table, 1)
        for athlete_id, key, value, source, lab_test_id in HISTORY_0008:
            connection.execute(
                text(
                    'INSERT INTO athlete_parameter_history (athlete_id, "key", value, source, '
                    "lab_test_id, created_at) VALUES (:a, :k, :v, :s, :l, :t)"
                ),
                {"a": athlete_id, "k": key, "v": value, "s": source, "l": lab_test_id, "t": STAMP},
            )
        connection.execute(text("DELETE FROM athletes WHERE id = 2"))
    engine.dispose()

    upgrade_database(settings)
    engine = make_engine(settings.url)
    entries = text('SELECT id, "key", source FROM athlete_parameter_history ORDER BY id')
    with engine.begin() as connection:
        assert connection.execute(entries).all() == [
            (1, "cp_w", "manual"),
            (2, "cda_m2", "manual"),
            (3, "mass_kg", "default"),
            (4, "crr", "default"),
            (5, "p_get_w", "default"),
            (6, "cda_m2", "manual"),
            (7, "cp_w", "lab_test"),
        ]
        connection.execute(
            text(
                'INSERT INTO athlete_parameter_history (athlete_id, "key", value, source, '
                "created_at) VALUES (1, 'crr', 0.004, 'default', :t)"
            ),
            {"t": STAMP},
        )
        newest = text("SELECT max(id) FROM athlete_parameter_history")
        assert connection.execute(newest).scalar_one() == 9
    with pytest.raises(IntegrityError), engine.begin() as connection:
        connection.execute(text("UPDATE athlete_parameter_history SET source = 'guessed'"))
    engine.dispose()

    command.downgrade(alembic_config(settings.url), "0008_ids_never_reused")
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        sources = text("SELECT DISTINCT source FROM athlete_parameter_history ORDER BY source")
        assert connection.execute(sources).scalars().all() == ["lab_test", "manual"]
    engine.dispose()


def test_0013_stores_the_refusal_checks_of_3mts_analysed_before(settings: Settings) -> None:
    """A done 3MT stored before 0013 has a fit but no `refusals`: the upgrade stores the checks'
    sentences once. A generated Table II subject 14 3MT passes every check (`[]`); the same fit
    with alpha 0.25/s, above the 0.2/s a fade over seconds allows, is refused for that; a
    result that already has its checks, and an interval test, are left as they were."""
    import json

    from pacinglab.physiology.three_minute_test import fit_three_minute_test

    from support.synthetic import synthetic_three_minute_test

    upgrade_database(settings, revision="0012_solve_constant_power")
    fit = fit_three_minute_test(*synthetic_three_minute_test(290.0, 18000.0, 0.031, seed=1))
    good = {"fit": fit.to_dict(), "warnings": []}
    fast = {"fit": {**fit.to_dict(), "alpha_per_s": 0.25}, "warnings": []}
    kept = {"fit": {**fit.to_dict(), "alpha_per_s": 0.25}, "refusals": ["as stored"]}
    interval = {"recovery_fit": {"recovery_a": 0.1}}
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        connection.execute(
            text("INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)"),
            {"t": STAMP},
        )
        _add_row(connection, "users", 1)
        _add_row(connection, "athletes", 1)
        for n, result in enumerate((good, fast, kept, interval), start=1):
            _add_row(connection, "lab_tests", n)
            connection.execute(
                text("UPDATE lab_tests SET result = :r, kind = :k WHERE id = :n"),
                {"r": json.dumps(result), "k": "interval" if result is interval else "3mt", "n": n},
            )
    engine.dispose()

    upgrade_database(settings)
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        stored = connection.execute(text("SELECT id, result FROM lab_tests ORDER BY id")).all()
    engine.dispose()
    results = {
        row_id: result if isinstance(result, dict) else json.loads(result)
        for row_id, result in stored
    }
    assert results[1] == {**good, "refusals": []}
    assert results[2]["fit"] == fast["fit"]
    assert len(results[2]["refusals"]) == 1
    assert "alpha" in results[2]["refusals"][0] and "0.25" in results[2]["refusals"][0]
    assert results[3] == kept
    assert results[4] == interval


def test_0014_measures_the_steepest_100_m_of_courses_stored_before(settings: Settings) -> None:
    """A course stored before 0014 has `max_grade` in its summary but not the grades over
    100 m: the upgrade measures them on its stored profile, once. A flat 1 km with one 25 m
    step up at 18.8 % and one down: ±4.7 % over 100 m (18.8 % × 25 / 100). A profile that
    lost a number gets null for both; a summary that has them, and every other key, is kept."""
    import json

    upgrade_database(settings, revision="0013_three_minute_test_refusals")
    distance_m = [25.0 * i for i in range(41)]
    elevation_m = [0.0] * 16 + [4.7] * 12 + [0.0] * 13
    stepped = {"distance_m": distance_m, "elevation_m": elevation_m}
    lost = {"distance_m": distance_m, "elevation_m": [None, *elevation_m[1:]]}
    summaries = [{"max_grade": 0.188}, {"max_grade": None}, {"steepest_climb_100m": 0.01,
                 "steepest_descent_100m": -0.01}]  # fmt: skip
    engine = make_engine(settings.url)
    with engine.begin() as connection:
        connection.execute(
            text("INSERT INTO blobs (sha256, size_bytes, created_at) VALUES ('ab', 1, :t)"),
            {"t": STAMP},
        )
        _add_row(connection, "users", 1)
        for n, (profile, summary) in enumerate(
            zip((stepped, lost, stepped), summaries, strict=True), 1
        ):
            _add_row(connection, "courses", n)
            connection.execute(
                text("UPDATE courses SET profile = :p, summary = :s WHERE id = :n"),
                {"p": json.dumps(profile), "s": json.dumps(summary), "n": n},
            )
    engine.dispose()

    upgrade_database(settings)
    engine = make_engine(settings.url)
    with engine.connect() as connection:
        stored = connection.execute(text("SELECT summary FROM courses ORDER BY id")).scalars()
        summaries_after = [s if isinstance(s, dict) else json.loads(s) for s in stored]
    engine.dispose()
    first, second, third = summaries_after
    assert first["max_grade"] == 0.188
    assert first["steepest_climb_100m"] == pytest.approx(0.047, abs=1e-12)
    assert first["steepest_descent_100m"] == pytest.approx(-0.047, abs=1e-12)
    assert second == {"max_grade": None, "steepest_climb_100m": None, "steepest_descent_100m": None}
    assert third == summaries[2]
