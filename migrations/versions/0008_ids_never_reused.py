"""Ids are never given again: on SQLite, every table with an integer id is rebuilt with
`AUTOINCREMENT`, so a row made after the newest one was deleted gets a new id, not the deleted
one's (a bookmarked `/solves/3` never shows another solve). PostgreSQL is left alone: its
sequences never go back.

Without `AUTOINCREMENT`, SQLite gives a new row the largest id in the table plus one; with it,
the largest id the table ever had plus one, kept in `sqlite_sequence`. This revision seeds
`sqlite_sequence` with each table's largest id now: an id deleted from the top of a table
before the upgrade is unknown to it and may be given once more; none deleted after.

The rebuild keeps every row, column, index and constraint, and each foreign key as it was.
It never drops a table that another one refers to, because with foreign keys on (as every
connection has them, `pacinglab.db.engine`) SQLite deletes the rows that refer to a dropped
table's rows (ON DELETE CASCADE), and `PRAGMA foreign_keys` cannot be turned off inside the
migration's transaction. So all the tables are renamed first (SQLite points their foreign keys
at the new names, from old table to old table), the new tables are made under the names,
filled parents first, and the old ones dropped children first, when nothing refers to them.

A later migration that copies one of these tables on SQLite (`batch_alter_table`) passes
`table_kwargs={"sqlite_autoincrement": True}` to keep this, carries the table's
`sqlite_sequence` over (the copy knows only the largest id left in it), and must not drop a
table other tables refer to, for the reason above (`0009_default_values` does all three).

The downgrade rebuilds the tables without `AUTOINCREMENT` (the same way): SQLite then gives
deleted ids again, as before this revision.

Revision ID: 0008_ids_never_reused
Revises: 0007_whatif_runs
Create Date: 2026-12-25
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0008_ids_never_reused"
down_revision: str | None = "0007_whatif_runs"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

TABLES = (
    "users",
    "api_tokens",
    "browser_sessions",
    "athletes",
    "athlete_parameter_history",
    "athlete_invitations",
    "courses",
    "lab_tests",
    "solves",
    "whatif_runs",
)
"""Every table with an integer id (`blobs` is keyed by its SHA-256)."""

OLD_PREFIX = "_0008_old_"


def upgrade() -> None:
    if op.get_context().dialect.name != "sqlite":
        return
    connection = _connection()
    _rebuild(connection, autoincrement=True)
    for table in TABLES:
        connection.execute(sa.text("DELETE FROM sqlite_sequence WHERE name = :t"), {"t": table})
        connection.execute(
            sa.text(
                f"INSERT INTO sqlite_sequence (name, seq) "
                f"SELECT :t, coalesce(max(id), 0) FROM {table}"
            ),
            {"t": table},
        )


def downgrade() -> None:
    if op.get_context().dialect.name != "sqlite":
        return
    _rebuild(_connection(), autoincrement=False)


def _connection() -> sa.Connection:
    """The database's connection; a refusal where SQL is only written (`--sql`): the rebuild
    reads the tables it copies."""
    if op.get_context().as_sql:
        raise RuntimeError(
            "0008_ids_never_reused rebuilds SQLite's tables from what it reads in them, so it "
            "cannot be written as SQL; run it on the database: pacinglab db upgrade"
        )
    return op.get_bind()


def _rebuild(connection: sa.Connection, *, autoincrement: bool) -> None:
    """Make every table of `TABLES` again, with or without `AUTOINCREMENT`, with its rows."""
    _begin(connection)
    reflected = sa.MetaData()
    for table in TABLES:
        sa.Table(table, reflected, autoload_with=connection)
    rebuilt = sa.MetaData()
    for table in reflected.sorted_tables:  # the referred `blobs` too, for the foreign keys
        copy = table.to_metadata(rebuilt)
        copy.dialect_kwargs["sqlite_autoincrement"] = autoincrement
        copy.primary_key.name = f"pk_{table.name}"  # as 0001 named it (AUTOINCREMENT: unnamed)
    parents_first = [table for table in rebuilt.sorted_tables if table.name in TABLES]
    for table in parents_first:
        connection.exec_driver_sql(f"ALTER TABLE {table.name} RENAME TO {OLD_PREFIX}{table.name}")
    for table in parents_first:
        connection.execute(sa.schema.CreateTable(table))
    for table in parents_first:
        columns = ", ".join(connection.dialect.identifier_preparer.quote(c.name) for c in table.c)
        connection.exec_driver_sql(
            f"INSERT INTO {table.name} ({columns}) SELECT {columns} FROM {OLD_PREFIX}{table.name}"
        )
    for table in reversed(parents_first):
        connection.exec_driver_sql(f"DROP TABLE {OLD_PREFIX}{table.name}")
    for table in parents_first:
        for index in table.indexes:
            connection.execute(sa.schema.CreateIndex(index))


def _begin(connection: sa.Connection) -> None:
    """Open the SQLite transaction now, if none is open: Python's sqlite3 opens one only before
    an INSERT, UPDATE or DELETE, and each statement before it would be committed on its own,
    so that a failure halfway would leave tables renamed. In one transaction, a failure leaves
    the tables of 0007 as they were."""
    if not connection.connection.dbapi_connection.in_transaction:
        connection.exec_driver_sql("BEGIN")
