"""Browser sessions: a signed cookie, and a CSRF token bound to it (signed double-submit).

The session cookie `pacinglab_session` holds `<payload>.<signature>`: the payload is base64url
JSON of the user id, the time of sign-in, the session's CSRF token and a fingerprint of the
user's password hash; the signature is HMAC-SHA256 of the payload under a key derived from
`PACINGLAB_SECRET_KEY`. Nothing is stored on the server, so any number of processes serve the
same sessions; a session ends when it expires (`SESSION_LIFETIME_S`), when the browser drops
the cookie (sign-out), or when the password changes (the fingerprint no longer matches).

The CSRF token is sent twice by the browser's script on every write: as the readable cookie
`pacinglab_csrf` and as the `X-CSRF-Token` header. A page of another site can make the browser
send the cookie but cannot read it to set the header. The token is also inside the signed
session, so a cookie planted from a sibling domain cannot pair with a forged header.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import json
import secrets
import time
from dataclasses import dataclass

from fastapi import Response

from pacinglab.settings import Settings
from pacinglab.users.models import User

SESSION_COOKIE = "pacinglab_session"
CSRF_COOKIE = "pacinglab_csrf"
CSRF_HEADER = "X-CSRF-Token"
SESSION_LIFETIME_S = 7 * 24 * 3600
CSRF_TOKEN_BYTES = 32
_KEY_LABEL = b"pacinglab.session.v1"


@dataclass(frozen=True)
class SessionClaims:
    """What a valid session cookie says."""

    user_id: int
    issued_at_s: int
    csrf_token: str
    password_fingerprint: str


def password_fingerprint(user: User) -> str:
    """A short digest of the user's password hash: a new password ends every old session."""
    return hashlib.sha256(user.password_hash.encode("utf-8")).hexdigest()[:16]


def _key(settings: Settings) -> bytes:
    return hmac.new(settings.secret_key.encode("utf-8"), _KEY_LABEL, hashlib.sha256).digest()


def _sign(settings: Settings, payload: bytes) -> str:
    digest = hmac.new(_key(settings), payload, hashlib.sha256).digest()
    return base64.urlsafe_b64encode(digest).rstrip(b"=").decode("ascii")


def issue_session(settings: Settings, user: User, *, now_s: int | None = None) -> SessionClaims:
    """New session claims for `user`, with a fresh CSRF token."""
    return SessionClaims(
        user_id=user.id,
        issued_at_s=int(time.time()) if now_s is None else now_s,
        csrf_token=secrets.token_urlsafe(CSRF_TOKEN_BYTES),
        password_fingerprint=password_fingerprint(user),
    )


def encode_session(settings: Settings, claims: SessionClaims) -> str:
    """The session cookie's value for `claims`."""
    document = {
        "u": claims.user_id,
        "t": claims.issued_at_s,
        "c": claims.csrf_token,
        "p": claims.password_fingerprint,
    }
    payload = base64.urlsafe_b64encode(
        json.dumps(document, separators=(",", ":")).encode("utf-8")
    ).rstrip(b"=")
    return f"{payload.decode('ascii')}.{_sign(settings, payload)}"


def decode_session(
    settings: Settings, value: str, *, now_s: int | None = None
) -> SessionClaims | None:
    """The claims of a session cookie, or None when it is forged, damaged or expired."""
    payload_text, _, signature = value.partition(".")
    if not payload_text or not signature:
        return None
    payload = payload_text.encode("ascii", errors="replace")
    if not hmac.compare_digest(_sign(settings, payload), signature):
        return None
    try:
        padded = payload + b"=" * (-len(payload) % 4)
        document = json.loads(base64.urlsafe_b64decode(padded))
        claims = SessionClaims(
            user_id=int(document["u"]),
            issued_at_s=int(document["t"]),
            csrf_token=str(document["c"]),
            password_fingerprint=str(document["p"]),
        )
    except (ValueError, KeyError, TypeError):
        return None
    now = int(time.time()) if now_s is None else now_s
    if not 0 <= now - claims.issued_at_s <= SESSION_LIFETIME_S:
        return None
    return claims


def set_session_cookies(response: Response, settings: Settings, claims: SessionClaims) -> None:
    """Set the session cookie (HttpOnly) and the CSRF cookie (readable by the page's script).

    Both are SameSite=Lax, and Secure (sent over HTTPS only) outside development.
    """
    secure = settings.env != "development"
    response.set_cookie(
        SESSION_COOKIE,
        encode_session(settings, claims),
        max_age=SESSION_LIFETIME_S,
        httponly=True,
        samesite="lax",
        secure=secure,
    )
    response.set_cookie(
        CSRF_COOKIE,
        claims.csrf_token,
        max_age=SESSION_LIFETIME_S,
        httponly=False,
        samesite="lax",
        secure=secure,
    )


def clear_session_cookies(response: Response, settings: Settings) -> None:
    """Tell the browser to drop both cookies."""
    secure = settings.env != "development"
    response.delete_cookie(SESSION_COOKIE, httponly=True, samesite="lax", secure=secure)
    response.delete_cookie(CSRF_COOKIE, httponly=False, samesite="lax", secure=secure)


def csrf_matches(claims: SessionClaims, cookie: str | None, header: str | None) -> bool:
    """True when the header equals the CSRF cookie and both equal the session's token."""
    if not cookie or not header:
        return False
    return hmac.compare_digest(cookie, header) and hmac.compare_digest(header, claims.csrf_token)
