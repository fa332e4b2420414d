"""Fault tests of the web service with real processes: `pacinglab serve` on a PostgreSQL schema
of this test's own, its clients on loopback.

- the server killed with SIGKILL while clients upload courses and lab tests, then started
  again: no half rows (every course and lab test has its `blobs` row and its file), no file
  left that no row lists (the restart sweeps them), every upload answered 2xx is there, and an
  upload that failed with a connection error succeeds when sent again;
- PostgreSQL ending the server's connections (`pg_terminate_backend`): a request in flight gets
  a 503 problem, never a 500, and the next requests succeed (`pool_pre_ping`).
- a file standing where an upload's blob folder goes: the upload is a 500 problem, and the
  same keep-alive connection answers the next requests (the upload too, once mended).

Each test adds a row to the table `fault | submitted | completed | lost | duplicated` (uploads
here: completed when answered 2xx and stored, lost when answered 2xx and not stored,
duplicated when stored more often than sent). Skipped, saying why, without PostgreSQL.
"""

from __future__ import annotations

import hashlib
import http.client
import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from sqlalchemy import create_engine, text

from pacinglab.blobs import BlobStore
from pacinglab.db.engine import make_engine
from pacinglab.db.revision import upgrade_to_head
from pacinglab.settings import Settings

from support.databases import POSTGRES_URL, postgres_schema
from support.faults import FAULT_TABLE, SUB_14, rolling_course_csv
from support.servers import Server, coach_token, wait_until
from support.synthetic import synthetic_three_minute_test

APPLICATION = "pacinglab-serve-under-test"
"""The `application_name` of the server's PostgreSQL connections: what the test terminates."""


@pytest.fixture
def settings(tmp_path: Path) -> Iterator[Settings]:
    """Settings of a PostgreSQL schema of this test's own, migrated; files sweep at once."""
    with postgres_schema() as (schema, url):
        url += f"&application_name={APPLICATION}-{schema}"
        settings = Settings(database_url=url, data_dir=tmp_path / "data", blob_sweep_after_s=0.0)
        upgrade_to_head(settings)
        yield settings


@pytest.fixture
def server(settings: Settings, tmp_path: Path) -> Iterator[Server]:
    running = Server(settings, tmp_path)
    try:
        yield running
    finally:
        running.stop()
        for log in sorted(tmp_path.glob("serve-*.log")):
            print(f"--- {log.name} (last lines)")
            print("\n".join(log.read_text(errors="replace").splitlines()[-15:]))


def three_minute_test_csv(seed: int) -> bytes:
    time_s, power_w = synthetic_three_minute_test(242.0, 7841.0, 0.0441, seed=seed, noise_w=5.0)
    rows = (f"{t:.0f},{p:.1f}" for t, p in zip(time_s, power_w, strict=True))
    return ("time_s,power_w\n" + "\n".join(rows) + "\n").encode("ascii")


def course_csv(index: int) -> bytes:
    """A distinct small course per upload (its own bytes, so its own blob)."""
    return rolling_course_csv(2_000.0 + 50.0 * index)


def record_row(fault: str, submitted: int, completed: int, lost: int, duplicated: int) -> None:
    FAULT_TABLE.append((fault, submitted, completed, lost, duplicated))
    print("\nfault | submitted | completed | lost | duplicated")
    for row in FAULT_TABLE:
        print(" | ".join(str(value) for value in row))


def stored_state(settings: Settings) -> tuple[dict[str, int], list[str], set[str], set[str]]:
    """Counts of stored courses by name and lab tests by file name (in a dict), the digests
    the rows refer to, the `blobs` rows, and the files in the blob folder."""
    engine = make_engine(settings.url)
    try:
        with engine.connect() as connection:
            courses = connection.execute(text("SELECT name, blob_sha256 FROM courses")).all()
            tests = connection.execute(text("SELECT filename, blob_sha256 FROM lab_tests")).all()
            blobs = set(connection.scalars(text("SELECT sha256 FROM blobs")))
    finally:
        engine.dispose()
    counts: dict[str, int] = {}
    for name, _ in [*courses, *tests]:
        counts[name] = counts.get(name, 0) + 1
    referenced = [sha256 for _, sha256 in [*courses, *tests]]
    root = BlobStore(settings.blob_dir).root
    files = {p.name for p in root.glob("??/*") if p.is_file()}
    return counts, referenced, blobs, files


def test_a_server_killed_during_uploads_leaves_no_half_rows(
    settings: Settings, server: Server
) -> None:
    base_url = server.start()
    clients, uploads_each = 4, 8
    tokens = [coach_token(settings, f"coach{i}@x.org") for i in range(clients)]
    answers: dict[str, int | str] = {}  # upload name → status, or the connection error
    athlete_ids = []
    for token in tokens:
        with httpx.Client(base_url=base_url, headers={"Authorization": f"Bearer {token}"}) as c:
            created = c.post("/athletes", json={"name": "Sub 14", "profile": SUB_14})
            assert created.status_code == 201, created.text
            athlete_ids.append(created.json()["id"])
    killed = threading.Event()

    def upload(client: httpx.Client, index: int, name: str, athlete_id: int) -> int:
        if index % 2 == 0:
            return client.post(
                "/courses",
                files={"file": (f"{name}.csv", course_csv(index), "text/csv")},
                data={"name": name},
            ).status_code
        return client.post(
            f"/athletes/{athlete_id}/tests",
            files={"file": (name, three_minute_test_csv(index), "text/csv")},
            data={"kind": "3mt"},
        ).status_code

    def client_run(number: int) -> None:
        headers = {"Authorization": f"Bearer {tokens[number]}"}
        with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
            for index in range(uploads_each):
                name = f"c{number}-u{index}" + ("" if index % 2 == 0 else ".csv")
                try:
                    answers[name] = upload(client, index, name, athlete_ids[number])
                except httpx.TransportError as error:
                    answers[name] = type(error).__name__
                    if killed.is_set():
                        return

    threads = [threading.Thread(target=client_run, args=(n,)) for n in range(clients)]
    for thread in threads:
        thread.start()
    wait_until(lambda: len(answers) >= clients * 2, 30.0, "the first uploads answered")
    killed.set()
    server.kill()
    for thread in threads:
        thread.join(timeout=60)
    base_url = server.start()  # the restart sweeps the files of uncommitted uploads

    counts, referenced, blobs, files = stored_state(settings)
    assert set(referenced) <= blobs  # every row's blob row is there …
    assert set(referenced) <= files  # … and its file
    assert files <= blobs  # no file without its row: the restart swept them
    assert not list(BlobStore(settings.blob_dir).root.glob("??/.*.tmp"))
    accepted = [name for name, status in answers.items() if status in (201, 202)]
    failed = [name for name, status in answers.items() if isinstance(status, str)]
    assert not [s for s in answers.values() if isinstance(s, int) and s not in (201, 202)]
    assert failed  # the kill cut some uploads off
    lost = [name for name in accepted if counts.get(name, 0) != 1]
    duplicated = [name for name, count in counts.items() if count > 1]
    record_row(
        "serve SIGKILL during uploads", len(answers), len(accepted), len(lost), len(duplicated)
    )
    assert (lost, duplicated) == ([], [])
    retried = 0
    for name in failed:  # sent again, unless the cut-off request had committed
        if counts.get(name):
            continue
        number, index = (int(part[1:]) for part in name.removesuffix(".csv").split("-"))
        headers = {"Authorization": f"Bearer {tokens[number]}"}
        with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
            assert upload(client, index, name, athlete_ids[number]) in (201, 202)
        retried += 1
    counts, referenced, blobs, files = stored_state(settings)
    assert all(counts.get(name) == 1 for name in answers)  # every upload there once
    assert set(referenced) <= blobs and set(referenced) <= files and files <= blobs
    print(f"{len(failed)} uploads cut off by the kill, {retried} sent again and stored")


def terminate_server_connections(settings: Settings) -> int:
    """End the server's PostgreSQL sessions (by their application_name); how many."""
    admin = create_engine(POSTGRES_URL)
    try:
        with admin.begin() as connection:
            return len(
                connection.execute(
                    text(
                        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                        "WHERE datname = current_database() AND pid <> pg_backend_pid() "
                        "AND application_name LIKE :name"
                    ),
                    {"name": f"{APPLICATION}-%"},
                ).all()
            )
    finally:
        admin.dispose()


def test_dropped_database_connections_answer_503_then_recover(
    settings: Settings, server: Server
) -> None:
    base_url = server.start()
    token = coach_token(settings, "coach@x.org")
    headers = {"Authorization": f"Bearer {token}"}
    statuses: list[int | str] = []
    stop = threading.Event()

    def reader() -> None:
        with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
            while not stop.is_set():
                try:
                    answer = client.get("/athletes", headers={"Cache-Control": "no-cache"})
                    kind = answer.headers.get("content-type", "")
                    problem = answer.status_code != 503 or kind == "application/problem+json"
                    statuses.append(answer.status_code if problem else f"503 as {kind}")
                except httpx.TransportError as error:
                    statuses.append(type(error).__name__)

    with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
        assert client.post("/athletes", json={"name": "A", "profile": SUB_14}).status_code == 201
    threads = [threading.Thread(target=reader) for _ in range(4)]
    for thread in threads:
        thread.start()
    terminated = 0
    try:
        for _ in range(5):
            time.sleep(0.4)
            terminated += terminate_server_connections(settings)
        time.sleep(0.5)
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=30)
    assert terminated > 0  # the server held connections, and they were ended
    assert set(statuses) <= {200, 503}, sorted(set(map(str, statuses)))
    with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
        after = [client.get("/athletes").status_code for _ in range(5)]
        created = client.post("/athletes", json={"name": "B", "profile": SUB_14})
    assert after == [200] * 5
    assert created.status_code == 201
    served = sum(1 for status in statuses if status == 200)
    refused = sum(1 for status in statuses if status == 503)
    print(f"{terminated} connections ended: {served} reads answered 200, {refused} answered 503")
    record_row("PostgreSQL connections terminated", len(statuses), served, 0, 0)


def test_a_500_keeps_the_connection_usable(settings: Settings, server: Server) -> None:
    """A course upload that the blob folder cannot take (a file stands where the upload's
    sub-folder goes, so the write fails with an error no handler knows) is answered with the
    whole 500 problem document; then, on the same keep-alive connection, `/healthz` answers
    200 and, the folder mended, the same upload 201. Before, uvicorn closed the connection
    after the 500 without `Connection: close`, and the next request on it failed
    (RemoteDisconnected, or a reset)."""
    api = server.start()
    token = coach_token(settings, "coach@x.org")
    data = course_csv(0)
    blocked = settings.blob_dir / hashlib.sha256(data).hexdigest()[:2]
    blocked.parent.mkdir(parents=True, exist_ok=True)
    blocked.write_bytes(b"a file where the blobs' sub-folder goes")
    upload = httpx.Request(
        "POST",
        f"{api}/courses",
        files={"file": ("fault.csv", data, "text/csv")},
        data={"name": "fault"},
        headers={"Authorization": f"Bearer {token}"},
    )
    path, body = upload.url.raw_path.decode(), upload.read()
    headers = {name: upload.headers[name] for name in ("Authorization", "Content-Type")}
    connection = http.client.HTTPConnection(upload.url.host, upload.url.port, timeout=30)
    try:
        connection.request("POST", path, body=body, headers=headers)
        failed = connection.getresponse()
        failed_bytes = failed.read()
        socket_used = connection.sock
        assert failed.status == 500, failed_bytes
        document = json.loads(failed_bytes)
        assert failed.getheader("Content-Type") == "application/problem+json"
        assert failed.getheader("Connection") is None and not failed.will_close
        assert document == {
            "type": "urn:pacinglab:problem:internal-error",
            "title": "Internal Server Error",
            "status": 500,
            "detail": "the service hit an internal error; try again, and report it if it persists",
        }
        connection.request("GET", "/healthz")
        health = connection.getresponse()
        assert (health.status, json.loads(health.read())) == (200, {"status": "ok"})
        blocked.unlink()
        connection.request("POST", path, body=body, headers=headers)
        stored = connection.getresponse()
        stored_bytes = stored.read()
        assert stored.status == 201, stored_bytes
        assert connection.sock is socket_used  # one connection throughout, never reopened
    finally:
        connection.close()
    counts, _, _, _ = stored_state(settings)
    assert counts == {"fault": 1}  # the 500 stored nothing; the upload sent again is there
    record_row("blob folder blocked during an upload (500)", 2, 1, 0, 0)
