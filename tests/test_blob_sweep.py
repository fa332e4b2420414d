"""`BlobStore.sweep`: the files of uploads that never committed are removed at start-up, once
older than the grace period; nothing a row lists, nor a fresh file of an upload in flight."""

from __future__ import annotations

import os
import time
from pathlib import Path

from sqlalchemy.orm import Session

from pacinglab.blobs import BlobStore
from pacinglab.db.base import Base
from pacinglab.db.engine import make_engine


def test_the_sweep_removes_only_old_files_no_row_lists(tmp_path: Path) -> None:
    """A file of an upload that never committed (no `blobs` row) and the temporary file of an
    interrupted write go once older than the grace period; a committed file and a fresh
    uncommitted one (an upload in flight elsewhere) stay."""
    engine = make_engine(f"sqlite:///{tmp_path / 'db.sqlite'}")
    Base.metadata.create_all(engine)
    store = BlobStore(tmp_path / "blobs")
    with Session(engine) as db_session:
        committed = store.stage(db_session, b"committed")
        db_session.commit()
    old_orphan, fresh_orphan = store.write(b"old orphan"), store.write(b"fresh orphan")
    temporary = store.path(old_orphan).parent / f".{old_orphan}.x1.tmp"
    temporary.write_bytes(b"half")
    hour_ago = time.time() - 3600
    for path in (store.path(old_orphan), temporary, store.path(committed)):
        os.utime(path, (hour_ago, hour_ago))
    with Session(engine) as db_session:
        assert store.sweep(db_session, older_than_s=600.0) == 2  # the old orphan, the .tmp
        assert store.orphans(db_session) == [fresh_orphan]
    assert store.exists(committed) and store.exists(fresh_orphan)
    assert not store.exists(old_orphan) and not temporary.exists()


def test_writing_bytes_already_there_makes_the_file_fresh(tmp_path: Path) -> None:
    """An upload of bytes an old orphan holds touches the file, so the sweep leaves it."""
    store = BlobStore(tmp_path / "blobs")
    sha256 = store.write(b"same bytes")
    hour_ago = time.time() - 3600
    os.utime(store.path(sha256), (hour_ago, hour_ago))
    assert store.write(b"same bytes") == sha256
    assert store.path(sha256).stat().st_mtime > time.time() - 60
