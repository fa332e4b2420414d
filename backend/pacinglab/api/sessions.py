"""Browser sessions: a random session id in a cookie, the session kept in the database, and
a CSRF token bound to it (double-submit).

The session cookie `pacinglab_session` holds a random id (256 bits, `secrets`); the database
keeps only its HMAC-SHA256 under `PACINGLAB_SECRET_KEY` (`session_id_hash`), beside the user,
the session's CSRF token and when it expires (`pacinglab.users.models.BrowserSession`). So a
copy of the database alone opens no session, and a new secret key ends every one. A session
ends when its row is deleted: sign-out deletes the asking browser's, a password change and
signing out everywhere delete all of the user's; or when it expires (`SESSION_LIFETIME_S`
after sign-in).

The CSRF token is sent twice by the browser's script on every write: as the readable cookie
`pacinglab_csrf` and as the `X-CSRF-Token` header. A page of another site can make the browser
send the cookie but cannot read it to set the header. The token is also kept with the session,
so a cookie planted from a sibling domain cannot pair with a forged header.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets

from fastapi import Response

from pacinglab.settings import Settings

SESSION_COOKIE = "pacinglab_session"
CSRF_COOKIE = "pacinglab_csrf"
CSRF_HEADER = "X-CSRF-Token"
SESSION_LIFETIME_S = 7 * 24 * 3600
SESSION_ID_BYTES = 32
CSRF_TOKEN_BYTES = 32


def new_session_id() -> str:
    """A new random session id, the value of the session cookie."""
    return secrets.token_urlsafe(SESSION_ID_BYTES)


def new_csrf_token() -> str:
    """A new random CSRF token."""
    return secrets.token_urlsafe(CSRF_TOKEN_BYTES)


def session_id_hash(settings: Settings, session_id: str) -> str:
    """What the database keeps of a session id: its HMAC-SHA256 under the secret key (hex)."""
    return hmac.new(
        settings.secret_key.encode("utf-8"), session_id.encode("utf-8"), hashlib.sha256
    ).hexdigest()


def set_session_cookies(
    response: Response, settings: Settings, *, session_id: str, csrf_token: str
) -> None:
    """Set the session cookie (HttpOnly) and the CSRF cookie (readable by the page's script).

    Both are SameSite=Lax, and Secure (sent over HTTPS only) outside development.
    """
    secure = settings.env != "development"
    response.set_cookie(
        SESSION_COOKIE,
        session_id,
        max_age=SESSION_LIFETIME_S,
        httponly=True,
        samesite="lax",
        secure=secure,
    )
    response.set_cookie(
        CSRF_COOKIE,
        csrf_token,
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


def csrf_matches(session_token: str, cookie: str | None, header: str | None) -> bool:
    """True when the header equals the CSRF cookie and both equal the session's token."""
    if not cookie or not header:
        return False
    return hmac.compare_digest(cookie, header) and hmac.compare_digest(header, session_token)
