"""Sign-in throttling: exponential back-off per account and per client address, answered
429 with Retry-After; and the back-off itself on a clock of the test's own."""

from __future__ import annotations

import os
import threading
import time

import pytest

from pacinglab.api.throttle import Backoff, LoginThrottle
from pacinglab.jobs.runtime import Runtime

from .api_setup import PASSWORD, make_person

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
    """Twenty unknown emails from one address, then the address must wait (429)."""
    login = f"{API}/auth/login"
    for n in range(20):
        answer = client.post(login, json={"email": f"n{n}@example.org", "password": "guess"})
        assert answer.status_code == 401
    refused = client.post(login, json={"email": "n20@example.org", "password": "guess"})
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
