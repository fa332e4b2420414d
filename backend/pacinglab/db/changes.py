"""Has the database changed? A counter of commits that costs microseconds to read.

`change_watch(engine)` gives, for a SQLite file, a `SQLiteChangeWatch`: one connection of its
own that never writes and reads `PRAGMA data_version`, which SQLite changes whenever another
connection commits a change to the file, in this process or any other (SQLite's documentation
of `PRAGMA data_version`). Reading it takes about 5 µs and no lock a writer waits for.
Other databases have no such cheap signal: `change_watch` gives None and callers must assume
that anything may have changed.
"""

from __future__ import annotations

import threading
from typing import Any

from sqlalchemy import Engine


class SQLiteChangeWatch:
    """A number that changes whenever any other connection commits to the SQLite file."""

    def __init__(self, engine: Engine) -> None:
        self._pooled = engine.raw_connection()
        self._connection: Any = self._pooled.driver_connection
        self._lock = threading.Lock()

    def version(self) -> int:
        """The file's current change counter (equal values: nothing committed in between)."""
        with self._lock:
            return int(self._connection.execute("PRAGMA data_version").fetchone()[0])

    def close(self) -> None:
        """Give the connection back."""
        with self._lock:
            self._pooled.close()


def change_watch(engine: Engine) -> SQLiteChangeWatch | None:
    """A watch of the engine's database when it is a SQLite file; None otherwise."""
    url = engine.url
    if url.get_backend_name() != "sqlite" or not url.database or url.database == ":memory:":
        return None
    return SQLiteChangeWatch(engine)
