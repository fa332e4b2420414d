"""Accounts, passwords (argon2id) and API tokens (random, stored as SHA-256)."""

from __future__ import annotations

import hashlib
import re
import secrets

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from sqlalchemy import select
from sqlalchemy.orm import Session

from pacinglab.db.base import utc_now
from pacinglab.errors import FieldError, InputError
from pacinglab.services_errors import AuthenticationFailed, Conflict, NotFound
from pacinglab.users.models import ROLES, ApiToken, User

MIN_PASSWORD_CHARS = 10
TOKEN_PREFIX = "plt_"
TOKEN_BYTES = 32
_EMAIL = re.compile(r"^[^@\s]+@[^@\s]+\.[^@\s]+$")
_hasher = PasswordHasher()


def normalise_email(email: str) -> str:
    """The stored form of an email address: trimmed, lower case; refused if malformed."""
    normalised = email.strip().lower()
    if not _EMAIL.match(normalised):
        raise InputError(f"email {email!r} is not an address like name@example.org")
    return normalised


def hash_token(token: str) -> str:
    """SHA-256 hex digest of an API token (enough for 256-bit random tokens)."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def get(*, db_session: Session, user_id: int) -> User:
    """The user with this id; NotFound otherwise."""
    user = db_session.get(User, user_id)
    if user is None:
        raise NotFound(f"no user {user_id}")
    return user


def get_by_email(*, db_session: Session, email: str) -> User | None:
    """The user with this email address, ignoring case; None when there is none."""
    return db_session.scalars(select(User).where(User.email == email.strip().lower())).first()


def create(*, db_session: Session, email: str, password: str, role: str = "coach") -> User:
    """A new user with an argon2id password hash. Conflict if the email is taken."""
    address = normalise_email(email)
    if role not in ROLES:
        raise InputError(f"role {role!r} is not one of {', '.join(ROLES)}")
    if len(password) < MIN_PASSWORD_CHARS:
        raise InputError(
            f"the password has {len(password)} characters; choose at least {MIN_PASSWORD_CHARS}"
        )
    if get_by_email(db_session=db_session, email=address) is not None:
        raise Conflict(f"{address} is already registered; sign in or reset the password")
    user = User(email=address, password_hash=_hasher.hash(password), role=role)
    db_session.add(user)
    db_session.flush()
    return user


def authenticate(*, db_session: Session, email: str, password: str) -> User:
    """The user whose email and password these are; AuthenticationFailed otherwise.

    The hash is upgraded in place when argon2's recommended parameters have changed.
    """
    user = get_by_email(db_session=db_session, email=email)
    if user is None:
        _hasher.hash(password)  # spend the same time as for a known user
        raise AuthenticationFailed("wrong email or password")
    try:
        _hasher.verify(user.password_hash, password)
    except (VerificationError, InvalidHashError):
        raise AuthenticationFailed("wrong email or password") from None
    if _hasher.check_needs_rehash(user.password_hash):
        user.password_hash = _hasher.hash(password)
    return user


def set_password(*, db_session: Session, user: User, password: str) -> None:
    """Replace the user's password."""
    if len(password) < MIN_PASSWORD_CHARS:
        raise InputError(
            f"the password has {len(password)} characters; choose at least {MIN_PASSWORD_CHARS}"
        )
    user.password_hash = _hasher.hash(password)
    db_session.flush()


def _check_current(user: User, password: str) -> None:
    """FieldError (field `current_password`) unless `password` is the user's password."""
    try:
        _hasher.verify(user.password_hash, password)
    except (VerificationError, InvalidHashError):
        raise FieldError(
            "the current password is not right; type the one you sign in with",
            loc=("current_password",),
        ) from None


def change_password(
    *, db_session: Session, user: User, current_password: str, new_password: str
) -> None:
    """Replace the user's password after checking the current one.

    FieldError naming `current_password` when it is wrong, `new_password` when the new one is
    shorter than MIN_PASSWORD_CHARS or the same as the current one. Every browser session of the
    user ends (a session carries a fingerprint of the password hash); API tokens stay.
    """
    _check_current(user, current_password)
    if len(new_password) < MIN_PASSWORD_CHARS:
        raise FieldError(
            f"the new password has {len(new_password)} characters; choose at least "
            f"{MIN_PASSWORD_CHARS}",
            loc=("new_password",),
        )
    if new_password == current_password:
        raise FieldError(
            "the new password is the current one; choose another",
            loc=("new_password",),
        )
    user.password_hash = _hasher.hash(new_password)
    db_session.flush()


def sign_out_everywhere(*, db_session: Session, user: User, password: str) -> int:
    """End every browser session of the user and revoke all their API tokens, after checking
    the password (FieldError naming `current_password` when wrong). The password is hashed
    again with a fresh salt, so the fingerprint every session carries no longer matches.
    Returns how many tokens were revoked."""
    _check_current(user, password)
    user.password_hash = _hasher.hash(password)
    live = [row for row in list_tokens(db_session=db_session, user=user) if not row.revoked]
    for row in live:
        row.revoked = True
    db_session.flush()
    return len(live)


def create_token(*, db_session: Session, user: User, name: str) -> tuple[ApiToken, str]:
    """A new API token for `user`: the row and the token itself, which is not stored."""
    name = name.strip()
    if not name or len(name) > 100:
        raise InputError("give the token a name of 1 to 100 characters, e.g. 'laptop'")
    token = TOKEN_PREFIX + secrets.token_urlsafe(TOKEN_BYTES)
    row = ApiToken(user_id=user.id, name=name, token_hash=hash_token(token))
    db_session.add(row)
    db_session.flush()
    return row, token


def list_tokens(*, db_session: Session, user: User) -> list[ApiToken]:
    """The user's tokens, newest first (revoked ones included)."""
    query = select(ApiToken).where(ApiToken.user_id == user.id).order_by(ApiToken.id.desc())
    return list(db_session.scalars(query))


def revoke_token(*, db_session: Session, user: User, token_id: int) -> ApiToken:
    """Revoke one of the user's tokens; NotFound for someone else's."""
    row = db_session.get(ApiToken, token_id)
    if row is None or row.user_id != user.id:
        raise NotFound(f"no API token {token_id} among yours")
    row.revoked = True
    db_session.flush()
    return row


TOKEN_USE_RESOLUTION_S = 60.0
"""How finely a token's last use is recorded (s)."""


def authenticate_token(*, db_session: Session, token: str) -> User:
    """The user of a valid, unrevoked API token (and record its use); AuthenticationFailed
    otherwise.

    `last_used_at` is written at most once every TOKEN_USE_RESOLUTION_S: writing it on every
    request would make each read a write, and SQLite serialises writers, so 50 concurrent
    readers would queue behind one another (p99 above a second where reads alone take ms)."""
    found = db_session.execute(
        select(ApiToken, User)
        .join(User, ApiToken.user_id == User.id)
        .where(ApiToken.token_hash == hash_token(token.strip()))
    ).first()  # one statement for both: the user's lazy load would be a second
    if found is None or found[0].revoked:
        raise AuthenticationFailed("unknown or revoked API token; create a new one")
    row, user = found
    now = utc_now()
    last = row.last_used_at
    if last is None or (now - last).total_seconds() >= TOKEN_USE_RESOLUTION_S:
        row.last_used_at = now
    return user
