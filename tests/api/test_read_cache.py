"""Repeated GETs answered from memory (pacinglab.api.read_cache): never stale, never shared.

Each test reads through HTTP, changes something (through the API, through another connection
to the same file, by revoking a token) and checks the next answer is the database's, not the
kept one. On PostgreSQL there is no change watch: nothing is kept, and the answers are the same.
"""

from __future__ import annotations

import asyncio
import warnings

import httpx
import pytest
from sqlalchemy import create_engine, text

from pacinglab.api import create_app
from pacinglab.api.read_cache import CachedAnswer, ReadCache
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

from support.api import SUBJECT_14, make_person

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # the test client warns of its httpx transport
    from fastapi.testclient import TestClient

API = "/api/v1"


def _athlete(client, runtime: Runtime):
    coach = make_person(runtime, "coach@example.org")
    created = client.post(
        f"{API}/athletes", headers=coach.headers, json={"name": "Sub 14", "profile": SUBJECT_14}
    )
    assert created.status_code == 201, created.text
    return coach, f"{API}/athletes/{created.json()['id']}"


def _sqlite(settings: Settings) -> bool:
    return settings.url.startswith("sqlite")


def test_a_repeated_read_is_a_hit_with_the_same_answer(client, runtime, settings) -> None:
    coach, url = _athlete(client, runtime)
    cache: ReadCache = client.app.state.read_cache
    cache.max_age_s = 3600.0  # however slow the machine, the second read is within the age
    first = client.get(url, headers=coach.headers)
    hits = cache.hits
    again = client.get(url, headers=coach.headers)
    assert again.status_code == first.status_code == 200
    assert again.content == first.content
    assert again.headers["etag"] == first.headers["etag"]
    assert again.headers["content-type"] == "application/json"
    assert cache.hits == hits + (1 if _sqlite(settings) else 0)
    if not _sqlite(settings):
        assert runtime.change_watch is None and len(cache) == 0


def test_a_kept_answer_answers_if_none_match_with_304(client, runtime) -> None:
    coach, url = _athlete(client, runtime)
    tag = client.get(url, headers=coach.headers).headers["etag"]
    client.get(url, headers=coach.headers)
    answer = client.get(url, headers={**coach.headers, "If-None-Match": tag})
    assert answer.status_code == 304
    assert answer.headers["etag"] == tag
    assert answer.content == b""


def test_a_write_through_the_api_is_read_at_once(client, runtime) -> None:
    coach, url = _athlete(client, runtime)
    for _ in range(2):
        assert client.get(url, headers=coach.headers).json()["profile"]["cp_w"] == 242.0
    changed = client.patch(url, headers=coach.headers, json={"cp_w": 250.0})
    assert changed.status_code == 200, changed.text
    assert client.get(url, headers=coach.headers).json()["profile"]["cp_w"] == 250.0


def test_a_commit_by_another_connection_is_read_at_once(client, runtime, settings) -> None:
    coach, url = _athlete(client, runtime)
    for _ in range(2):
        assert client.get(url, headers=coach.headers).json()["name"] == "Sub 14"
    other = create_engine(settings.url)  # another connection, as another process would have
    try:
        with other.begin() as connection:
            connection.execute(text("UPDATE athletes SET name = 'Renamed'"))
    finally:
        other.dispose()
    assert client.get(url, headers=coach.headers).json()["name"] == "Renamed"


def test_a_revoked_token_is_refused_at_once(client, runtime) -> None:
    coach, url = _athlete(client, runtime)
    made = client.post(f"{API}/tokens", headers=coach.headers, json={"name": "script"})
    assert made.status_code == 201, made.text
    script = {"Authorization": f"Bearer {made.json()['token']}"}
    for _ in range(2):
        assert client.get(url, headers=script).status_code == 200
    gone = client.delete(f"{API}/tokens/{made.json()['id']}", headers=coach.headers)
    assert gone.status_code == 204
    assert client.get(url, headers=script).status_code == 401


def test_one_users_kept_answer_is_not_anothers(client, runtime) -> None:
    coach, url = _athlete(client, runtime)
    other = make_person(runtime, "other@example.org")
    for _ in range(2):
        assert client.get(url, headers=coach.headers).status_code == 200
    assert client.get(url, headers=other.headers).status_code == 404
    assert client.get(url).status_code == 401


def test_answers_older_than_the_age_limit_are_not_used(client, runtime, settings) -> None:
    if not _sqlite(settings):
        pytest.skip("nothing is kept without a change watch")
    coach, url = _athlete(client, runtime)
    cache: ReadCache = client.app.state.read_cache
    cache.max_age_s = 0.0
    client.get(url, headers=coach.headers)
    stores, hits = cache.stores, cache.hits
    client.get(url, headers=coach.headers)
    assert cache.hits == hits and cache.stores == stores + 1


def test_the_cache_can_be_turned_off(settings: Settings) -> None:
    with TestClient(create_app(settings.model_copy(update={"read_cache": False}))) as client:
        runtime = client.app.state.runtime
        coach, url = _athlete(client, runtime)
        assert client.app.state.read_cache is None
        assert client.get(url, headers=coach.headers).status_code == 200


def _answer(version: int, body: bytes = b"{}") -> CachedAnswer:
    return CachedAnswer(version, 0.0, 200, [], body, None)


def test_an_answer_computed_across_a_commit_is_not_kept() -> None:
    cache = ReadCache(max_age_s=1e9)
    assert cache.lookup(("a",), 7) is None
    cache.store(("a",), _answer(7), version_after=8)
    assert len(cache) == 0 and cache.lookup(("a",), 8) is None
    cache.store(("a",), _answer(8), version_after=8)
    assert cache.lookup(("a",), 8) is not None
    assert cache.lookup(("a",), 9) is None and len(cache) == 0


def test_the_least_recently_used_answer_is_dropped_first() -> None:
    cache = ReadCache(max_entries=2, max_age_s=1e9)
    cache.lookup(("a",), 1)
    for key in ("a", "b"):
        cache.store((key,), _answer(1), version_after=1)
    assert cache.lookup(("a",), 1) is not None
    cache.store(("c",), _answer(1), version_after=1)
    assert cache.lookup(("b",), 1) is None
    assert cache.lookup(("a",), 1) is not None and cache.lookup(("c",), 1) is not None


def test_concurrent_identical_reads_are_computed_once(settings: Settings) -> None:
    """Ten clients ask for the same athlete at once: one computes, nine take its answer."""
    app = create_app(settings)

    async def scenario() -> tuple[list[httpx.Response], int, int]:
        async with app.router.lifespan_context(app):
            runtime = app.state.runtime
            coach = make_person(runtime, "coach@example.org")
            transport = httpx.ASGITransport(app=app)
            async with httpx.AsyncClient(transport=transport, base_url="http://test") as client:
                created = await client.post(
                    f"{API}/athletes",
                    headers=coach.headers,
                    json={"name": "Sub 14", "profile": SUBJECT_14},
                )
                url = f"{API}/athletes/{created.json()['id']}"
                cache: ReadCache = app.state.read_cache
                cache.max_age_s = 3600.0
                stores, hits = cache.stores, cache.hits
                answers = await asyncio.gather(
                    *(client.get(url, headers=coach.headers) for _ in range(10))
                )
                return answers, cache.stores - stores, cache.hits - hits

    answers, stores, hits = asyncio.run(scenario())
    assert [a.status_code for a in answers] == [200] * 10
    assert len({a.content for a in answers}) == 1
    if _sqlite(settings):
        assert (stores, hits) == (1, 9)
    else:
        assert (stores, hits) == (0, 0)


def test_the_kept_bodies_stay_within_their_byte_limit() -> None:
    cache = ReadCache(max_total_bytes=250, max_age_s=1e9)
    cache.lookup(("a",), 1)
    for key in ("a", "b", "c"):
        cache.store((key,), _answer(1, b"x" * 100), version_after=1)
    assert cache.bytes == 200 and len(cache) == 2
    assert cache.lookup(("a",), 1) is None  # the oldest went first
    cache.store(("b",), _answer(1, b"y" * 10), version_after=1)  # replaced, not added
    assert cache.bytes == 110
    cache.lookup(("b",), 2)  # a commit: everything goes
    assert cache.bytes == 0 and len(cache) == 0
