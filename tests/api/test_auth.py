"""Signing in: the session cookie and its CSRF token (double-submit), API tokens, sign-out."""

from __future__ import annotations

import hashlib
import hmac
from datetime import datetime, timedelta

import pytest
from sqlalchemy import select

from pacinglab.api import create_app
from pacinglab.api.sessions import CSRF_COOKIE, SESSION_COOKIE, SESSION_LIFETIME_S
from pacinglab.db.base import as_utc, utc_now
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings
from pacinglab.users.models import ApiToken, BrowserSession

from support.api import PASSWORD, SUBJECT_14, TestClient, course_csv, make_person

API = "/api/v1"
PRODUCTION_KEY = "Qm7vT2xZp9LwR4cYh8NbJ3sKd6FgU1eA"
"""A 32-character secret of 32 different characters (160 bits by its frequencies)."""
NEW_ATHLETE = {"name": "Sub 14", "profile": SUBJECT_14}


def set_cookies(response) -> dict[str, str]:
    """The Set-Cookie headers of a response, by cookie name."""
    return {header.split("=", 1)[0]: header for header in response.headers.get_list("set-cookie")}


def test_login_sets_the_session_and_csrf_cookies(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    answer = client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert body["user"] == {**body["user"], "id": coach.user_id, "role": "coach"}
    cookies = set_cookies(answer)
    session, csrf = cookies[SESSION_COOKIE].lower(), cookies[CSRF_COOKIE].lower()
    assert "httponly" in session and "samesite=lax" in session
    assert "httponly" not in csrf and "samesite=lax" in csrf
    assert "secure" not in session  # development serves plain HTTP
    assert client.cookies[CSRF_COOKIE] == body["csrf_token"]

    # reads need no CSRF header
    assert client.get(f"{API}/users/me").json()["email"] == coach.email
    # a write with the cookie but without the header is refused; with the header it passes
    refused = client.post(f"{API}/athletes", json=NEW_ATHLETE)
    assert refused.status_code == 403
    assert refused.json()["type"] == "urn:pacinglab:problem:csrf"
    wrong = client.post(f"{API}/athletes", json=NEW_ATHLETE, headers={"X-CSRF-Token": "forged"})
    assert wrong.status_code == 403
    made = client.post(
        f"{API}/athletes", json=NEW_ATHLETE, headers={"X-CSRF-Token": body["csrf_token"]}
    )
    assert made.status_code == 201, made.text

    # a planted CSRF cookie equal to a forged header does not match the signed session
    client.cookies.set(CSRF_COOKIE, "planted")
    planted = client.post(f"{API}/athletes", json=NEW_ATHLETE, headers={"X-CSRF-Token": "planted"})
    assert planted.status_code == 403
    client.cookies.set(CSRF_COOKIE, body["csrf_token"])

    # sign-out drops the cookies and ends the session on the server: a copy of the cookie
    # kept from before no longer signs in
    kept = client.cookies[SESSION_COOKIE]
    out = client.post(f"{API}/auth/logout", headers={"X-CSRF-Token": body["csrf_token"]})
    assert out.status_code == 204
    assert SESSION_COOKIE not in client.cookies
    assert client.get(f"{API}/users/me").status_code == 401
    client.cookies.set(SESSION_COOKIE, kept)
    replayed = client.get(f"{API}/users/me")
    assert replayed.status_code == 401
    assert replayed.json()["detail"] == "the session has ended or expired; sign in again"


def test_wrong_password_and_tampered_session_are_401(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    wrong = client.post(f"{API}/auth/login", json={"email": coach.email, "password": "nope"})
    assert wrong.status_code == 401
    assert wrong.json()["detail"] == "wrong email or password"
    assert SESSION_COOKIE not in client.cookies
    client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    session_id = client.cookies[SESSION_COOKIE]
    assert client.get(f"{API}/users/me").status_code == 200
    client.cookies.set(
        SESSION_COOKIE, session_id[:-2] + ("xx" if session_id[-2:] != "xx" else "yy")
    )
    answer = client.get(f"{API}/users/me")
    assert answer.status_code == 401
    assert answer.headers["www-authenticate"] == "Bearer"


def test_cookies_are_secure_outside_development(settings: Settings) -> None:
    production = settings.model_copy(update={"env": "production", "secret_key": PRODUCTION_KEY})
    with TestClient(create_app(production), base_url="https://testserver") as client:
        coach = make_person(client.app.state.runtime, "coach@example.org")
        answer = client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
        assert answer.status_code == 200
        for header in set_cookies(answer).values():
            assert "secure" in header.lower()


def test_api_tokens_need_no_csrf_and_stop_working_when_revoked(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    made = client.post(f"{API}/tokens", json={"name": "laptop"}, headers=coach.headers)
    assert made.status_code == 201, made.text
    token = made.json()
    assert token["token"].startswith("plt_") and token["name"] == "laptop"
    bearer = {"Authorization": f"Bearer {token['token']}"}
    # a write with a bearer token and no CSRF header
    assert client.post(f"{API}/athletes", json=NEW_ATHLETE, headers=bearer).status_code == 201
    listed = client.get(f"{API}/tokens", headers=bearer).json()
    assert [t["name"] for t in listed] == ["laptop", "tests"]
    assert all("token" not in t for t in listed)  # shown once, never again
    assert client.delete(f"{API}/tokens/{token['id']}", headers=coach.headers).status_code == 204
    revoked = client.get(f"{API}/users/me", headers=bearer)
    assert revoked.status_code == 401
    assert "revoked" in revoked.json()["detail"]
    assert client.get(f"{API}/users/me", headers=coach.headers).status_code == 200


def test_a_token_with_an_expiry_stops_working_when_it_passes(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    made = client.post(
        f"{API}/tokens", json={"name": "ci", "expires_in_days": 30}, headers=coach.headers
    )
    assert made.status_code == 201, made.text
    expires_at = datetime.fromisoformat(made.json()["expires_at"])
    created_at = datetime.fromisoformat(made.json()["created_at"])
    assert expires_at - created_at == pytest.approx(timedelta(days=30), abs=timedelta(seconds=5))
    bearer = {"Authorization": f"Bearer {made.json()['token']}"}
    assert client.get(f"{API}/users/me", headers=bearer).status_code == 200
    with runtime.session_factory() as db_session:
        row = db_session.get(ApiToken, made.json()["id"])
        row.expires_at = utc_now() - timedelta(seconds=1)
        db_session.commit()
    expired = client.get(f"{API}/users/me", headers=bearer)
    assert expired.status_code == 401
    assert "API token 'ci' expired at" in expired.json()["detail"]
    # a token without an expiry lasts until it is revoked; a bad number of days is named
    listed = {t["name"]: t for t in client.get(f"{API}/tokens", headers=coach.headers).json()}
    assert listed["tests"]["expires_at"] is None
    bad = client.post(
        f"{API}/tokens", json={"name": "x", "expires_in_days": 0}, headers=coach.headers
    )
    assert bad.status_code == 422
    assert bad.json()["errors"][0]["loc"] == ["body", "expires_in_days"]


def test_an_athlete_user_cannot_upload_a_course(client, runtime: Runtime) -> None:
    rider = make_person(runtime, "rider@example.org", role="athlete")
    answer = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=rider.headers
    )
    assert answer.status_code == 403
    assert answer.json()["type"] == "urn:pacinglab:problem:forbidden"
    assert answer.json()["detail"] == (
        "only a coach can upload courses; ask your coach to add this one"
    )


def test_the_database_keeps_a_keyed_hash_of_the_session_id_and_its_expiry(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    answer = client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    session_id = client.cookies[SESSION_COOKIE]
    assert len(session_id) == 43  # 32 random bytes, base64url
    with runtime.session_factory() as db_session:
        (row,) = db_session.scalars(select(BrowserSession)).all()
        # HMAC-SHA256 of the id under the secret key, never the id itself
        expected = hmac.new(
            runtime.settings.secret_key.encode(), session_id.encode(), hashlib.sha256
        ).hexdigest()
        assert row.id_hash == expected != session_id
        assert row.csrf_token == answer.json()["csrf_token"]
        lifetime = as_utc(row.expires_at) - as_utc(row.created_at)
        assert lifetime == timedelta(seconds=SESSION_LIFETIME_S) == timedelta(days=7)
        row.expires_at = utc_now() - timedelta(seconds=1)
        db_session.commit()
    expired = client.get(f"{API}/users/me")
    assert expired.status_code == 401
    assert expired.json()["detail"] == "the session has ended or expired; sign in again"
    # the next sign-in of the user clears the expired row away
    client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    with runtime.session_factory() as db_session:
        (row,) = db_session.scalars(select(BrowserSession)).all()
        assert row.id_hash != expected


def test_a_new_secret_key_ends_every_session(settings: Settings) -> None:
    with TestClient(create_app(settings)) as client:
        coach = make_person(client.app.state.runtime, "coach@example.org")
        client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
        session_id = client.cookies[SESSION_COOKIE]
        assert client.get(f"{API}/users/me").status_code == 200
    rotated = settings.model_copy(update={"secret_key": "another secret key, just as long"})
    with TestClient(create_app(rotated)) as client:
        client.cookies.set(SESSION_COOKIE, session_id)
        assert client.get(f"{API}/users/me").status_code == 401
