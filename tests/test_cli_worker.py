"""`pacinglab worker` refuses to start, with one line saying what to do, where it could not
work: no broker, a database not migrated, a bad concurrency. Workers that run jobs are in
tests/faults."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def data_dir(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    folder = tmp_path / "data"
    monkeypatch.setenv("PACINGLAB_DATA_DIR", str(folder))
    for name in ("PACINGLAB_DATABASE_URL", "PACINGLAB_ENV", "PACINGLAB_SECRET_KEY"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("PACINGLAB_BROKER_URL", "redis://127.0.0.1:6379/15")
    return folder


def refused(cli, *argv: str) -> str:
    code, _, err = cli("worker", *argv)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    return err


def test_worker_without_a_broker_is_refused(
    cli, data_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("PACINGLAB_BROKER_URL")
    assert "PACINGLAB_BROKER_URL is not set" in refused(cli)


def test_worker_on_a_database_not_migrated_is_refused(cli, data_dir: Path) -> None:
    assert "run `pacinglab db upgrade`" in refused(cli)
    assert not (data_dir / "pacinglab.db").exists()  # nothing made on the way


def test_worker_concurrency_out_of_range_is_refused(cli, data_dir: Path) -> None:
    assert "--concurrency 0 is not 1–64" in refused(cli, "--concurrency", "0")


def test_a_broker_that_is_not_redis_is_refused(
    cli, data_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PACINGLAB_BROKER_URL", "amqp://guest:hunter2@localhost//")
    err = refused(cli)
    assert "PACINGLAB_BROKER_URL has 'amqp' where a Redis URL needs redis://" in err
    assert "hunter2" not in err  # a password in the URL is not echoed
