"""The database: engine and sessions, the ORM base, deferred jobs, and the migration runner."""

from pacinglab.db.base import Base, utc_now
from pacinglab.db.engine import (
    defer_job,
    make_engine,
    make_session_factory,
    pending_jobs,
    transaction,
)
from pacinglab.db.migrate import upgrade_database

__all__ = [
    "Base",
    "defer_job",
    "make_engine",
    "make_session_factory",
    "pending_jobs",
    "transaction",
    "upgrade_database",
    "utc_now",
]
