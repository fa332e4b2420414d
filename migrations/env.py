"""Alembic environment of PacingLab's database.

The database is, in order: the connection given by `pacinglab.db.migrate.upgrade_database`
(in `config.attributes["connection"]`), the `sqlalchemy.url` of the configuration, or the
`PACINGLAB_DATABASE_URL` of the environment (`pacinglab.settings.Settings`).
"""

from __future__ import annotations

from alembic import context
from sqlalchemy import Connection, pool

from pacinglab.db.engine import make_engine
from pacinglab.db.registry import load_models

config = context.config
target_metadata = load_models()


def _url() -> str:
    url = config.get_main_option("sqlalchemy.url")
    if url:
        return url
    from pacinglab.settings import Settings

    return Settings().url


def _configure(connection: Connection) -> None:
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=connection.dialect.name == "sqlite",
        compare_type=True,
    )


def run_migrations_offline() -> None:
    """Write the SQL to standard output instead of running it (`alembic upgrade --sql`)."""
    context.configure(url=_url(), target_metadata=target_metadata, literal_binds=True)
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    """Run the migrations on the given connection, or on a new one to the configured URL."""
    connection = config.attributes.get("connection")
    if connection is not None:
        _configure(connection)
        with context.begin_transaction():
            context.run_migrations()
        return
    engine = make_engine(_url(), poolclass=pool.NullPool)
    try:
        with engine.connect() as new_connection:
            _configure(new_connection)
            with context.begin_transaction():
                context.run_migrations()
            new_connection.commit()
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
