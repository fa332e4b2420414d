"""Which new passwords are refused, and why: too short, one character repeated, or on the
shipped list of the most commonly used ones (NCSC's top 100,000)."""

from __future__ import annotations

import pytest

from pacinglab.users.passwords import (
    MIN_PASSWORD_CHARS,
    common_passwords,
    hash_password,
    password_problem,
    verify_password,
)


def test_the_shipped_list_is_the_published_one_in_lower_case() -> None:
    listed = common_passwords()
    # the NCSC list's first 100, then the 101 other entries of 10+ characters among its
    # first 2,000 or so
    assert len(listed) == 201
    assert all(p == p.lower() and p.strip() == p for p in listed)
    # the list's first entries, in its order: 123456, 123456789, qwerty, password, 111111
    assert {"123456", "123456789", "qwerty", "password", "111111"} <= listed
    assert sum(len(p) >= MIN_PASSWORD_CHARS for p in listed) > 100


@pytest.mark.parametrize(
    ("password", "problem"),
    [
        ("short", "has 5 characters; choose at least 10"),
        ("PASSWORD123", "is one of the most commonly used passwords"),
        ("1234567890", "is one of the most commonly used passwords"),
        ("££££££££££", "is one character repeated ('£')"),
        ("correct horse battery staple", None),
        ("1234567890x", None),  # near a listed one, but not on the list
    ],
)
def test_password_problem_names_what_is_wrong(password: str, problem: str | None) -> None:
    found = password_problem(password)
    assert found == problem or (problem is not None and found.startswith(problem))


def test_a_hash_verifies_its_password_only() -> None:
    made = hash_password("correct horse battery staple")
    assert made.startswith("$argon2id$")
    assert verify_password(made, "correct horse battery staple")
    assert not verify_password(made, "correct horse battery stapler")
    assert not verify_password("not a hash", "anything")
