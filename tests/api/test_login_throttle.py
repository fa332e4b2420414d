"""Sign-in throttling: exponential back-off per account and per client address, answered
429 with Retry-After; the back-off itself on a clock of the test's own; and, on a real
`pacinglab serve`, the client's address taken from `X-Forwarded-For` only where the peer is a
proxy named in PACINGLAB_TRUSTED_PROXIES."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import pytest

from pacinglab.api.throttle import Backoff, LoginThrottle
from pacinglab.jobs.runtime import Runtime
from pacinglab.settings import Settings

from support.api import PASSWORD, SUBJECT_14, make_person
from support.servers import Server, coach_token

API = "/api/v1"


class Clock:
    """A clock the test moves."""

    def __init__(self) -> None:
        self.now_s = 1000.0

    def __call__(self) -> float:
        return self.now_s


def test_back_off_doubles_after_the_free_attempts_up_to_its_cap() -> None:
    backoff = Backoff(free_attempts=5, base_delay_s=1.0, max_delay_s=900.0)
    # 5 free, then 1, 2, 4, ... s: 2^(n - 5); 2^10 = 1024 s is over the 900 s cap
    assert [backoff.delay_s(n) for n in range(4, 10)] == [0.0, 1.0, 2.0, 4.0, 8.0, 16.0]
    assert backoff.delay_s(15) == 900.0


def test_an_account_waits_after_five_attempts_and_a_success_forgets_them() -> None:
    clock = Clock()
    throttle = LoginThrottle(clock=clock)
    for _ in range(5):
        assert throttle.begin(email="Coach@Example.org", address="a") == 0
    # the 6th must come 1 s after the 5th; too early it is refused and not counted
    assert throttle.begin(email="coach@example.org", address="b") == 1
    clock.now_s += 1.0
    assert throttle.begin(email="coach@example.org", address="c") == 0
    assert throttle.begin(email="coach@example.org", address="d") == 2  # 6 counted: 2^1 s
    clock.now_s += 0.5
    assert throttle.begin(email="coach@example.org", address="d") == 2  # 1.5 s left, rounded up
    clock.now_s += 1.5
    assert throttle.begin(email="coach@example.org", address="d") == 0
    throttle.succeeded(email="COACH@example.org", address="d")
    assert all(throttle.begin(email="coach@example.org", address="e") == 0 for _ in range(5))


def test_an_address_waits_after_twenty_attempts_whatever_the_email() -> None:
    clock = Clock()
    throttle = LoginThrottle(clock=clock)
    for n in range(20):
        assert throttle.begin(email=f"person{n}@example.org", address="10.0.0.7") == 0
    assert throttle.begin(email="new@example.org", address="10.0.0.7") == 1
    assert throttle.begin(email="new@example.org", address="10.0.0.8") == 0  # another address
    # a success gives back its own attempt only: the address still waits
    throttle.succeeded(email="person3@example.org", address="10.0.0.7")
    assert throttle.begin(email="new2@example.org", address="10.0.0.7") == 0  # 19 + 1
    assert throttle.begin(email="new3@example.org", address="10.0.0.7") == 1
    # an hour without attempts forgets the address
    clock.now_s += 3600.0
    assert throttle.begin(email="new4@example.org", address="10.0.0.7") == 0


def test_repeated_wrong_passwords_answer_429_with_retry_after(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    login = f"{API}/auth/login"
    for _ in range(5):
        wrong = client.post(login, json={"email": coach.email, "password": "not the password"})
        assert wrong.status_code == 401
    refused = client.post(login, json={"email": coach.email, "password": PASSWORD})
    assert refused.status_code == 429  # even the right password waits: it is not checked
    assert refused.headers["retry-after"] == "1"
    assert refused.headers["content-type"] == "application/problem+json"
    assert refused.json()["type"] == "urn:pacinglab:problem:too-many-attempts"
    assert "try again in 1 s" in refused.json()["detail"]
    # another account is not held up by this one
    other = make_person(runtime, "other@example.org")
    assert client.post(login, json={"email": other.email, "password": PASSWORD}).status_code == 200
    time.sleep(1.05)
    assert client.post(login, json={"email": coach.email, "password": PASSWORD}).status_code == 200
    # the success forgot the account's attempts: a wrong password is a plain 401 again
    again = client.post(login, json={"email": coach.email, "password": "not the password"})
    assert again.status_code == 401


@pytest.mark.parametrize("database_url", ["sqlite"], indirect=True)
def test_unknown_emails_count_against_the_address(client) -> None:
    """Twenty unknown emails from one address, then the address must wait (429). The
    application itself never reads X-Forwarded-For (the server applies the proxies of
    PACINGLAB_TRUSTED_PROXIES before it): another address in it each time changes nothing."""
    login = f"{API}/auth/login"
    for n in range(20):
        answer = client.post(
            login,
            json={"email": f"n{n}@example.org", "password": "guess"},
            headers={"X-Forwarded-For": f"203.0.113.{n + 1}"},
        )
        assert answer.status_code == 401
    refused = client.post(
        login,
        json={"email": "n20@example.org", "password": "guess"},
        headers={"X-Forwarded-For": "203.0.113.21"},
    )
    assert refused.status_code == 429
    assert refused.headers["retry-after"] == "1"


def test_passwords_are_checked_on_the_hashing_threads_only(
    client, runtime: Runtime, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Sign-in and a password change check and hash in the executor of their own
    (`pacinglab.api.hashing`), never on a request thread or the event loop."""
    from pacinglab.users import passwords

    threads: list[str] = []
    verify, hash_password = passwords.verify_password, passwords.hash_password

    def recording_verify(password_hash: str, password: str) -> bool:
        threads.append(threading.current_thread().name)
        return verify(password_hash, password)

    def recording_hash(password: str) -> str:
        threads.append(threading.current_thread().name)
        return hash_password(password)

    coach = make_person(runtime, "coach@example.org")
    monkeypatch.setattr(passwords, "verify_password", recording_verify)
    monkeypatch.setattr(passwords, "hash_password", recording_hash)
    signed_in = client.post(f"{API}/auth/login", json={"email": coach.email, "password": PASSWORD})
    assert signed_in.status_code == 200
    changed = client.post(
        f"{API}/users/me/password",
        json={"current_password": PASSWORD, "new_password": "a new passphrase of mine"},
        headers={"X-CSRF-Token": signed_in.json()["csrf_token"]},
    )
    assert changed.status_code == 204, changed.text
    # the sign-in's check, then the change's check of the current one and hash of the new one
    assert len(threads) == 3
    assert all(name.startswith("password-hashing") for name in threads), threads
    hashing = client.app.state.password_hashing
    assert hashing.workers == max(1, (os.cpu_count() or 2) // 2)


def test_the_counts_stay_bounded_and_keep_the_keys_that_wait() -> None:
    """With room for 10 keys, 20 attempts from 20 new emails and addresses would make 40;
    when full, the keys within their free attempts are dropped, the waiting ones kept."""
    clock = Clock()
    throttle = LoginThrottle(max_keys=10, clock=clock)
    for _ in range(5):
        throttle.begin(email="guessed@example.org", address="10.0.0.1")
    for n in range(20):
        throttle.begin(email=f"n{n}@example.org", address=f"10.0.1.{n}")
        assert len(throttle) <= 11  # at most max_keys before an attempt's two new keys
    assert throttle.begin(email="guessed@example.org", address="10.0.9.9") == 1  # still waits


@contextmanager
def serving(tmp_path: Path, environment: dict[str, str]) -> Iterator[tuple[str, Settings]]:
    """A real `pacinglab serve` on a free loopback port (its own SQLite database), with
    `environment` added: the URL of its API, and the settings of its database. The tests'
    clients connect from 127.0.0.1, as a proxy on the same machine would."""
    data_dir = tmp_path / "data"
    settings = Settings(database_url=f"sqlite:///{data_dir / 'pacinglab.db'}", data_dir=data_dir)
    server = Server(settings, tmp_path, environment)
    try:
        yield server.start(), settings
    finally:
        server.stop()


def sign_in_statuses(api: str, forwarded_for: list[str | None]) -> list[int]:
    """The status of one wrong sign-in per entry, each for an email of its own (so that only
    the address throttle can refuse it), sent with that `X-Forwarded-For` (none for None)."""
    statuses = []
    with httpx.Client(base_url=api, timeout=30) as client:
        for n, address in enumerate(forwarded_for):
            headers = {} if address is None else {"X-Forwarded-For": address}
            body = {"email": f"guess{n}@example.org", "password": "a wrong guess"}
            statuses.append(client.post("/auth/login", json=body, headers=headers).status_code)
    return statuses


def invitation_url(api: str, settings: Settings, forwarded_proto: str) -> str:
    """The link of an invitation a new coach asks for with `X-Forwarded-Proto`: built from
    the request's scheme and host."""
    token = coach_token(settings, "coach@example.org")
    with httpx.Client(base_url=api, headers={"Authorization": f"Bearer {token}"}) as client:
        athlete = client.post("/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}).json()
        invited = client.post(
            f"/athletes/{athlete['id']}/invitations",
            json={"email": "rider@example.org"},
            headers={"X-Forwarded-Proto": forwarded_proto},
        )
    assert invited.status_code == 201, invited.text
    return invited.json()["url"]


def test_a_forwarded_for_header_from_an_untrusted_peer_is_not_believed(tmp_path: Path) -> None:
    """No PACINGLAB_TRUSTED_PROXIES: 40 wrong sign-ins from 127.0.0.1, each naming another
    address in X-Forwarded-For, all count against 127.0.0.1, so the 21st (past the address's
    20 free attempts, within the 1 s it must then wait) and every one after is 429. uvicorn's
    default believed the header from loopback: 40 × 401, and no throttle. X-Forwarded-Proto
    is not believed either: an invitation link stays http."""
    with serving(tmp_path, {}) as (api, settings):
        statuses = sign_in_statuses(api, [f"203.0.113.{n + 1}" for n in range(40)])
        assert statuses == [401] * 20 + [429] * 20
        assert invitation_url(api, settings, "https").startswith("http://127.0.0.1:")


def test_a_trusted_proxy_names_the_address_the_throttle_counts(tmp_path: Path) -> None:
    """PACINGLAB_TRUSTED_PROXIES=127.0.0.1: the address in X-Forwarded-For is the client's.
    Twenty wrong sign-ins from 203.0.113.7 use its free attempts and the 21st is 429; another
    client that sends a false address of its own before the proxy's entry is counted by the
    address the proxy added (the last), and waits too; another client behind the proxy
    (203.0.113.8) and the proxy's own address are not held up. (The held address is asked
    again at once after its 429, within the 1 s it must wait: a 429 checks no password.)
    X-Forwarded-Proto is believed: an https link."""
    with serving(tmp_path, {"PACINGLAB_TRUSTED_PROXIES": "127.0.0.1"}) as (api, settings):
        held = "203.0.113.7"
        statuses = sign_in_statuses(
            api, [held] * 21 + [f"198.51.100.1, {held}", "203.0.113.8", None]
        )
        assert statuses == [401] * 20 + [429, 429] + [401, 401]
        assert invitation_url(api, settings, "https").startswith("https://127.0.0.1:")
