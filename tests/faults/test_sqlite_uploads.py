"""Large uploads at once on the embedded SQLite default, against a real `pacinglab serve`.

Each upload is read and its file staged before its write transaction begins, and that
transaction only inserts rows, so SQLite's write lock is held for milliseconds per upload and
no upload waits out the busy timeout (`pacinglab.db.engine.SQLITE_BUSY_TIMEOUT_S`) behind
another's parsing. Four ride CSVs (lab tests) and four course CSVs of about 3 MB each are sent
at once: every one is answered 2xx, and every stored row is whole — its `blobs` row, its file
with the bytes sent, a course's profile, a lab test's finished analysis.
benchmarks/bench_upload_memory.py measures 8 uploads of 19 MB and the server's memory.
"""

from __future__ import annotations

import hashlib
import threading
import time
from pathlib import Path

import httpx
from sqlalchemy import text

from pacinglab.blobs import BlobStore
from pacinglab.db.engine import make_engine
from pacinglab.db.revision import upgrade_to_head
from pacinglab.settings import Settings

from support.faults import FILE_BYTES, SUB_14, course_csv, ride_csv
from support.servers import Server, coach_token

EACH_KIND = 4
ANALYSIS_TIMEOUT_S = 120.0


def test_eight_large_uploads_at_once_on_sqlite_are_all_stored_whole(tmp_path: Path) -> None:
    settings = Settings(data_dir=tmp_path / "data")
    assert settings.url.startswith("sqlite:")
    upgrade_to_head(settings)
    token = coach_token(settings, "coach@x.org")
    files = {f"ride-{i}.csv": ride_csv(i) for i in range(EACH_KIND)}
    files |= {f"course-{i}.csv": course_csv(i) for i in range(EACH_KIND)}
    assert all(0.95 < len(data) / FILE_BYTES < 1.05 for data in files.values())
    server = Server(settings, tmp_path)
    try:
        base_url = server.start()
        headers = {"Authorization": f"Bearer {token}"}
        with httpx.Client(base_url=base_url, headers=headers) as client:
            created = client.post("/athletes", json={"name": "Sub 14", "profile": SUB_14})
            assert created.status_code == 201, created.text
            athlete_id = created.json()["id"]
        answers: dict[str, httpx.Response] = {}
        ready = threading.Barrier(len(files))

        def send(name: str) -> None:
            course = name.startswith("course")
            with httpx.Client(base_url=base_url, headers=headers, timeout=120) as client:
                ready.wait()
                answers[name] = client.post(
                    "/courses" if course else f"/athletes/{athlete_id}/tests",
                    files={"file": (name, files[name], "text/csv")},
                    data={"name": name} if course else {"kind": "ride"},
                )

        started = time.perf_counter()
        threads = [threading.Thread(target=send, args=(name,)) for name in files]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        slowest_s = time.perf_counter() - started
        statuses = {name: answer.status_code for name, answer in answers.items()}
        expected = {name: 201 if name.startswith("course") else 202 for name in files}
        assert statuses == expected, {n: a.text[:300] for n, a in answers.items()}
        print(f"{len(files)} uploads of about {FILE_BYTES / 1e6:.0f} MB at once: {slowest_s:.1f} s")

        with httpx.Client(base_url=base_url, headers=headers, timeout=30) as client:
            deadline = time.monotonic() + ANALYSIS_TIMEOUT_S
            for name, answer in answers.items():
                if name.startswith("course"):
                    continue
                url = f"/tests/{answer.json()['id']}"
                while (test := client.get(url).json())["status"] in ("queued", "running"):
                    assert time.monotonic() < deadline, f"{name} is still {test['status']}"
                    time.sleep(0.2)
                assert test["status"] == "done", test
    finally:
        server.stop()

    engine = make_engine(settings.url)
    try:
        with engine.connect() as connection:
            rows = connection.execute(
                text(
                    "SELECT name AS stored, blob_sha256, length_m, profile FROM courses "
                    "UNION ALL SELECT filename, blob_sha256, NULL, result FROM lab_tests"
                )
            ).all()
            blobs = dict(connection.execute(text("SELECT sha256, size_bytes FROM blobs")).all())
    finally:
        engine.dispose()
    store = BlobStore(settings.blob_dir)
    assert sorted(row.stored for row in rows) == sorted(files)  # each once
    for row in rows:
        data = files[row.stored]
        assert row.blob_sha256 == hashlib.sha256(data).hexdigest()
        assert blobs[row.blob_sha256] == len(data)
        assert store.read(row.blob_sha256) == data
        assert row.profile  # a course's cleaned profile, a lab test's analysis
        if row.length_m is not None:  # a course: 2 m between its points
            assert row.length_m == 2.0 * (data.count(b"\n") - 2)
