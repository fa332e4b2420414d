"""Passwords: which ones are accepted, and their argon2id hashes.

A new password needs at least MIN_PASSWORD_CHARS characters, not all the same one, and must
not be one of the most commonly used passwords (`common_passwords.txt`, compared ignoring
case). That list is the first 100 entries of the UK National Cyber Security Centre's list of
the 100,000 passwords most often found in breaches (derived from Have I Been Pwned's Pwned
Passwords; published by the NCSC in 2019 as `PwnedPasswordsTop100k.txt`, kept in SecLists as
`Passwords/Common-Credentials/100k-most-used-passwords-NCSC.txt`), then the 101 other entries
of 10 or more characters among roughly its first 2,000 (shorter ones are refused by their
length already): 201 in all.

Hashing and checking cost tens of milliseconds of CPU each by design; the web service runs
them in a small executor of their own (`pacinglab.api.hashing`), never in a request thread.
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

from pacinglab.errors import FieldError

MIN_PASSWORD_CHARS = 10
COMMON_PASSWORDS_FILE = "common_passwords.txt"

_hasher = PasswordHasher()


@cache
def common_passwords() -> frozenset[str]:
    """The commonly used passwords that are refused, in lower case."""
    text = (files("pacinglab.users") / COMMON_PASSWORDS_FILE).read_text(encoding="utf-8")
    return frozenset(line.strip().lower() for line in text.splitlines() if line.strip())


def password_problem(password: str) -> str | None:
    """Why `password` is refused as a new password, in words a person can act on; None when
    it is accepted."""
    if len(password) < MIN_PASSWORD_CHARS:
        return f"has {len(password)} characters; choose at least {MIN_PASSWORD_CHARS}"
    if len(set(password)) == 1:
        return f"is one character repeated ({password[0]!r}); choose a passphrase of a few words"
    if password.lower() in common_passwords():
        return (
            "is one of the most commonly used passwords, the first that attackers try; "
            "choose another, say a few unrelated words"
        )
    return None


def check_new_password(password: str, *, field: str, label: str = "the password") -> None:
    """FieldError naming `field` when `password` is refused (see `password_problem`)."""
    problem = password_problem(password)
    if problem is not None:
        raise FieldError(f"{label} {problem}", loc=(field,))


def hash_password(password: str) -> str:
    """The argon2id hash of `password` (with a fresh random salt)."""
    return _hasher.hash(password)


def verify_password(password_hash: str, password: str) -> bool:
    """Whether `password` is the one `password_hash` was made from."""
    try:
        return _hasher.verify(password_hash, password)
    except (VerificationError, InvalidHashError):
        return False


def needs_rehash(password_hash: str) -> bool:
    """Whether the hash was made with other parameters than argon2's recommended ones."""
    return _hasher.check_needs_rehash(password_hash)


UNKNOWN_USER_HASH = _hasher.hash("no account has this password")
"""A hash to check a password against when the email is unknown, so that a wrong email takes
as long to answer as a wrong password (the answer does not tell which accounts exist)."""
