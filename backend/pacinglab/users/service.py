"""Accounts, passwords (argon2id, `pacinglab.users.passwords`), API tokens (random, stored
as SHA-256) and browser sessions (stored as a keyed hash of their id, see
`pacinglab.api.sessions`).

The functions that take a `password_hash` were given one made outside (the web service makes
them in an executor of their own, `pacinglab.api.hashing`); the others hash here.
"""

from __future__ import annotations

import hashlib
import re
import secrets
from datetime import datetime, timedelta

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from pacinglab.db.base import as_utc, utc_now
from pacinglab.errors import AuthenticationFailed, Conflict, FieldError, InputError, NotFound
from pacinglab.text import clean_name
from pacinglab.users.models import ROLES, ApiToken, BrowserSession, User
from pacinglab.users.passwords import (
    UNKNOWN_USER_HASH,
    check_new_password,
    hash_password,
    needs_rehash,
    verify_password,
)
from pacinglab.users.schemas import EMAIL_PATTERN

TOKEN_PREFIX = "plt_"
TOKEN_BYTES = 32
MAX_TOKEN_DAYS = 3650
_EMAIL = re.compile(EMAIL_PATTERN)


def normalise_email(email: str) -> str:
    """The stored form of an email address: trimmed, lower case; refused if malformed
    (FieldError naming `email`)."""
    normalised = email.strip().lower()
    if not _EMAIL.match(normalised):
        raise FieldError(f"email {email!r} is not an address like name@example.org", loc=("email",))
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
    """The user with this email address, ignoring case; None when there is none, as for a
    text no account's address can be (`EMAIL_PATTERN`: one holding NUL, say)."""
    address = email.strip().lower()
    if not _EMAIL.match(address):
        return None
    return db_session.scalars(select(User).where(User.email == address)).first()


def check_new_account(*, db_session: Session, email: str, role: str = "coach") -> str:
    """The normalised email of a new account of `role`; InputError for a malformed email or an
    unknown role, Conflict when the email is taken."""
    address = normalise_email(email)
    if role not in ROLES:
        raise FieldError(f"role {role!r} is not one of {', '.join(ROLES)}", loc=("role",))
    if get_by_email(db_session=db_session, email=address) is not None:
        raise Conflict(f"{address} is already registered; sign in or reset the password")
    return address


def create(*, db_session: Session, email: str, password: str, role: str = "coach") -> User:
    """A new user with an argon2id password hash. Conflict if the email is taken; FieldError
    (`password`) for a password `pacinglab.users.passwords` refuses."""
    address = check_new_account(db_session=db_session, email=email, role=role)
    check_new_password(password, field="password")
    return create_with_hash(
        db_session=db_session, email=address, password_hash=hash_password(password), role=role
    )


def create_with_hash(*, db_session: Session, email: str, password_hash: str, role: str) -> User:
    """A new user whose password (already checked) was hashed outside."""
    address = check_new_account(db_session=db_session, email=email, role=role)
    user = User(email=address, password_hash=password_hash, role=role)
    db_session.add(user)
    db_session.flush()
    return user


def password_hash_of(*, db_session: Session, email: str) -> tuple[int, str] | None:
    """The id and password hash of the user with this email, None when there is none."""
    user = get_by_email(db_session=db_session, email=email)
    return None if user is None else (user.id, user.password_hash)


def authenticate(*, db_session: Session, email: str, password: str) -> User:
    """The user whose email and password these are; AuthenticationFailed otherwise (for the
    command line and scripts; the web service checks the password in its own executor).

    The hash is upgraded in place when argon2's recommended parameters have changed.
    """
    user = get_by_email(db_session=db_session, email=email)
    if not verify_password(UNKNOWN_USER_HASH if user is None else user.password_hash, password):
        raise AuthenticationFailed("wrong email or password")
    assert user is not None  # the unknown-user hash matches no password given
    if needs_rehash(user.password_hash):
        user.password_hash = hash_password(password)
    return user


def set_password(*, db_session: Session, user: User, password: str) -> None:
    """Replace the user's password and end their browser sessions."""
    check_new_password(password, field="password")
    set_password_hash(db_session=db_session, user=user, password_hash=hash_password(password))


def set_password_hash(*, db_session: Session, user: User, password_hash: str) -> None:
    """Replace the user's password hash (made outside) and end every browser session of
    theirs; API tokens stay."""
    user.password_hash = password_hash
    end_sessions(db_session=db_session, user=user)
    db_session.flush()


WRONG_CURRENT_PASSWORD = "the current password is not right; type the one you sign in with"


def check_password_change(*, current_password: str, new_password: str) -> None:
    """FieldError naming `new_password` when the new one is refused (too short, one repeated
    character, commonly used, or the same as the current one). The current one is checked
    against the hash by the caller (`WRONG_CURRENT_PASSWORD` naming `current_password`)."""
    check_new_password(new_password, field="new_password", label="the new password")
    if new_password == current_password:
        raise FieldError(
            "the new password is the current one; choose another",
            loc=("new_password",),
        )


def change_password(
    *, db_session: Session, user: User, current_password: str, new_password: str
) -> None:
    """Replace the user's password after checking the current one (FieldError naming
    `current_password` when wrong; `check_password_change` for the new one). Every browser
    session of the user ends; API tokens stay."""
    if not verify_password(user.password_hash, current_password):
        raise FieldError(WRONG_CURRENT_PASSWORD, loc=("current_password",))
    check_password_change(current_password=current_password, new_password=new_password)
    set_password_hash(db_session=db_session, user=user, password_hash=hash_password(new_password))


def sign_out_everywhere(*, db_session: Session, user: User) -> tuple[int, int]:
    """End every browser session of the user and revoke all their API tokens; the password
    stays. Returns how many sessions ended and how many tokens were revoked."""
    ended = end_sessions(db_session=db_session, user=user)
    live = [row for row in list_tokens(db_session=db_session, user=user) if not row.revoked]
    for row in live:
        row.revoked = True
    db_session.flush()
    return ended, len(live)


def start_session(
    *, db_session: Session, user_id: int, id_hash: str, csrf_token: str, lifetime_s: float
) -> BrowserSession:
    """A new browser session of the user (its id already hashed); the user's expired sessions
    are deleted on the way."""
    now = utc_now()
    db_session.execute(
        delete(BrowserSession).where(
            BrowserSession.user_id == user_id, BrowserSession.expires_at <= now
        )
    )
    row = BrowserSession(
        user_id=user_id,
        id_hash=id_hash,
        csrf_token=csrf_token,
        created_at=now,
        expires_at=now + timedelta(seconds=lifetime_s),
    )
    db_session.add(row)
    db_session.flush()
    return row


def delete_expired_sessions(*, db_session: Session, limit: int) -> int:
    """Delete at most `limit` expired browser sessions of any user, oldest expiry first (the
    reaper's periodic clean-up, in small batches that hold their locks briefly); how many."""
    expired = (
        select(BrowserSession.id)
        .where(BrowserSession.expires_at <= utc_now())
        .order_by(BrowserSession.expires_at)
        .limit(limit)
    )
    ids = list(db_session.scalars(expired))
    if not ids:
        return 0
    result = db_session.execute(delete(BrowserSession).where(BrowserSession.id.in_(ids)))
    return int(result.rowcount or 0)


def session_user(*, db_session: Session, id_hash: str) -> tuple[User, BrowserSession] | None:
    """The user and the session with this id hash, None when there is none or it expired."""
    found = db_session.execute(
        select(User, BrowserSession)
        .join(BrowserSession, BrowserSession.user_id == User.id)
        .where(BrowserSession.id_hash == id_hash)
    ).first()
    if found is None or as_utc(found[1].expires_at) <= utc_now():
        return None
    return found[0], found[1]


def end_session(*, db_session: Session, session_id: int) -> None:
    """End one browser session (sign-out)."""
    db_session.execute(delete(BrowserSession).where(BrowserSession.id == session_id))


def end_sessions(*, db_session: Session, user: User) -> int:
    """End every browser session of the user; how many there were."""
    result = db_session.execute(delete(BrowserSession).where(BrowserSession.user_id == user.id))
    return int(result.rowcount or 0)


def create_token(
    *, db_session: Session, user: User, name: str, expires_in_days: int | None = None
) -> tuple[ApiToken, str]:
    """A new API token for `user`: the row and the token itself, which is not stored. With
    `expires_in_days` (1 to MAX_TOKEN_DAYS) it stops working that many days from now."""
    name = clean_name(name)
    if not name or len(name) > 100:
        raise InputError(
            "give the token a name of 1 to 100 characters, e.g. 'laptop' (control and format "
            "characters, such as a right-to-left override, are left out and not counted)"
        )
    expires_at: datetime | None = None
    if expires_in_days is not None:
        if not 1 <= expires_in_days <= MAX_TOKEN_DAYS:
            raise FieldError(
                f"expires_in_days = {expires_in_days} is outside 1–{MAX_TOKEN_DAYS} days; "
                "leave it out for a token that lasts until it is revoked",
                loc=("expires_in_days",),
            )
        expires_at = utc_now() + timedelta(days=expires_in_days)
    token = TOKEN_PREFIX + secrets.token_urlsafe(TOKEN_BYTES)
    row = ApiToken(user_id=user.id, name=name, token_hash=hash_token(token), expires_at=expires_at)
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
    if row.expires_at is not None and as_utc(row.expires_at) <= now:
        raise AuthenticationFailed(
            f"the API token {row.name!r} expired at {as_utc(row.expires_at):%Y-%m-%d %H:%M} "
            "UTC; create a new one"
        )
    last = row.last_used_at
    if last is None or (now - last).total_seconds() >= TOKEN_USE_RESOLUTION_S:
        row.last_used_at = now
    return user
