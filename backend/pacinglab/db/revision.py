"""Where a database stands: is it there, which Alembic revision it is at, and bringing it to
the newest one, with a database that cannot be opened reported as one line a person can act on."""

from __future__ import annotations

from pathlib import Path

from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy.engine.url import make_url
from sqlalchemy.exc import OperationalError

from pacinglab.db.engine import make_engine
from pacinglab.db.migrate import alembic_config, upgrade_database
from pacinglab.errors import InputError
from pacinglab.settings import Settings


def shown_url(url: str) -> str:
    """A database URL with its password hidden, for printing."""
    return make_url(url).render_as_string(hide_password=True)


def has_database(settings: Settings) -> bool:
    """False for a SQLite file that does not exist yet (no revision to report)."""
    parsed = make_url(settings.url)
    if parsed.get_backend_name() != "sqlite" or not parsed.database:
        return True
    return parsed.database == ":memory:" or Path(parsed.database).exists()


def current_revision(settings: Settings) -> str | None:
    """The Alembic revision the database is at (None before the first migration)."""
    engine = make_engine(settings.url)
    try:
        with engine.connect() as connection:
            return MigrationContext.configure(connection).get_current_revision()
    except OperationalError as error:
        raise unreachable_error(settings, error) from None
    finally:
        engine.dispose()


def head_revision(settings: Settings) -> str | None:
    """The newest revision of the migrations."""
    return ScriptDirectory.from_config(alembic_config(settings.url)).get_current_head()


def unreachable_error(settings: Settings, error: Exception) -> InputError:
    """The one-line error for a database that cannot be opened."""
    reason = str(getattr(error, "orig", None) or error).strip().splitlines()[0]
    return InputError(
        f"cannot open the database {shown_url(settings.url)} ({reason}); "
        "check PACINGLAB_DATABASE_URL or PACINGLAB_DATA_DIR"
    )


def upgrade_to_head(settings: Settings) -> None:
    """Bring the database to the newest revision; InputError when it cannot be opened."""
    try:
        upgrade_database(settings)
    except OperationalError as error:
        raise unreachable_error(settings, error) from None
