"""Changing the password with the current one, and signing out everywhere: the other
browsers' sessions end, the asking browser stays signed in after a change, and signing out
everywhere (no password asked) ends every session and revokes the API tokens."""

from __future__ import annotations

from pacinglab.api.sessions import CSRF_COOKIE, SESSION_COOKIE
from pacinglab.jobs.runtime import Runtime

from support.api import PASSWORD, make_person

API = "/api/v1"
NEW_PASSWORD = "a new password of mine"


def _sign_in(client, email: str, password: str) -> tuple[str, dict[str, str]]:
    """Sign in with the client's cookie jar: the session cookie and the CSRF header."""
    answer = client.post(f"{API}/auth/login", json={"email": email, "password": password})
    assert answer.status_code == 200, answer.text
    return client.cookies[SESSION_COOKIE], {"X-CSRF-Token": answer.json()["csrf_token"]}


def _with_session(client, session: str) -> int:
    """The status of `GET /users/me` with only this session cookie."""
    client.cookies.clear()
    client.cookies.set(SESSION_COOKIE, session)
    return client.get(f"{API}/users/me").status_code


def test_changing_the_password_needs_the_current_one_and_ends_other_sessions(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    other_browser, _ = _sign_in(client, coach.email, PASSWORD)
    client.cookies.clear()
    session, csrf = _sign_in(client, coach.email, PASSWORD)

    def change(current: str, new: str):
        return client.post(
            f"{API}/users/me/password",
            json={"current_password": current, "new_password": new},
            headers=csrf,
        )

    wrong = change("not my password", NEW_PASSWORD)
    assert wrong.status_code == 422
    assert wrong.headers["content-type"] == "application/problem+json"
    assert wrong.json()["errors"][0]["loc"] == ["body", "current_password"]
    assert "current password is not right" in wrong.json()["detail"]
    short = change(PASSWORD, "short")
    assert short.status_code == 422
    assert short.json()["errors"][0]["loc"] == ["body", "new_password"]
    assert "5 characters; choose at least 10" in short.json()["detail"]

    changed = change(PASSWORD, NEW_PASSWORD)
    assert changed.status_code == 204, changed.text
    renewed = client.cookies[SESSION_COOKIE]
    assert renewed != session and CSRF_COOKIE in client.cookies
    # the asking browser stays signed in; its old cookie and the other browser's are over
    assert _with_session(client, renewed) == 200
    assert _with_session(client, session) == 401
    assert _with_session(client, other_browser) == 401
    # the API token still works; the old password no longer signs in, the new one does
    assert client.get(f"{API}/users/me", headers=coach.headers).status_code == 200
    client.cookies.clear()
    old = client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    assert old.status_code == 401
    _sign_in(client, coach.email, NEW_PASSWORD)


def test_signing_out_everywhere_ends_every_session_and_revokes_every_token(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    other_browser, _ = _sign_in(client, coach.email, PASSWORD)
    client.cookies.clear()
    _, csrf = _sign_in(client, coach.email, PASSWORD)
    url = f"{API}/users/me/sign-out-everywhere"
    assert client.post(url).status_code == 403  # a cookie write needs its CSRF header

    done = client.post(url, headers=csrf)
    assert done.status_code == 200, done.text
    # the two sign-ins above, and make_person's token
    assert done.json() == {"ended_sessions": 2, "revoked_tokens": 1}
    assert SESSION_COOKIE not in client.cookies
    assert _with_session(client, other_browser) == 401
    assert client.get(f"{API}/users/me", headers=coach.headers).status_code == 401
    # the password itself is unchanged: signing in again works
    client.cookies.clear()
    _sign_in(client, coach.email, PASSWORD)


def test_a_commonly_used_or_one_character_password_is_refused_by_name(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    _, csrf = _sign_in(client, coach.email, PASSWORD)
    for new, why in (
        ("QwertyUiop", "is one of the most commonly used passwords"),  # the list, any case
        ("1q2w3e4r5t", "is one of the most commonly used passwords"),
        ("zzzzzzzzzzzz", "is one character repeated ('z')"),
    ):
        answer = client.post(
            f"{API}/users/me/password",
            json={"current_password": PASSWORD, "new_password": new},
            headers=csrf,
        )
        assert answer.status_code == 422, new
        assert answer.json()["errors"][0]["loc"] == ["body", "new_password"]
        assert answer.json()["detail"].startswith(f"the new password {why}")
    # nothing changed: the password still signs in
    client.cookies.clear()
    _sign_in(client, coach.email, PASSWORD)
