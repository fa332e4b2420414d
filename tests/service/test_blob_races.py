"""Uploads of the same new file at the same time: each stores it, none fails on the key.

The `blobs` row is inserted idempotently (`pacinglab.blobs.insert_blob_row`). Before, each
upload looked the row up and added it when missing; two transactions that both looked before
either committed both added it, and the second commit failed with `IntegrityError: UNIQUE
constraint failed: blobs.sha256` (6 to 8 of 10 concurrent uploads answered 500).
"""

from __future__ import annotations

import threading

from sqlalchemy import func, select

from pacinglab.blobs import Blob
from pacinglab.jobs.runtime import Runtime

WAIT_S = 1.0


def test_two_transactions_staging_the_same_new_file_both_commit(recorded_runtime) -> None:
    runtime: Runtime = recorded_runtime[0]
    store, sessions = runtime.blob_store, runtime.session_factory
    data = b"time_s,power_w\n0,100\n1,200\n"
    errors: list[BaseException] = []

    first = sessions()
    sha256 = store.stage(first, data)

    def second_upload() -> None:
        try:
            with sessions() as second:
                assert store.stage(second, data) == sha256
                second.commit()
        except BaseException as error:  # reported by the main thread
            errors.append(error)

    # the second upload runs while the first is uncommitted: it waits for the first's row (or,
    # before, committed its own row at once, and the first then failed on the key)
    thread = threading.Thread(target=second_upload)
    thread.start()
    thread.join(WAIT_S)
    first.commit()
    first.close()
    thread.join()
    assert not errors, errors

    with sessions() as db_session:
        rows = db_session.scalar(
            select(func.count()).select_from(Blob).where(Blob.sha256 == sha256)
        )
        assert rows == 1
        assert store.orphans(db_session) == []
    assert store.read(sha256) == data


def test_a_rolled_back_second_upload_keeps_the_first_ones_file(recorded_runtime) -> None:
    runtime: Runtime = recorded_runtime[0]
    store, sessions = runtime.blob_store, runtime.session_factory
    data = b"the same bytes twice"
    with sessions() as first:
        sha256 = store.stage(first, data)
        first.commit()
    with sessions() as second:
        assert store.stage(second, data) == sha256  # the row is there: nothing is added
        second.rollback()
    assert store.read(sha256) == data  # a committed row lists it, so the file stays
