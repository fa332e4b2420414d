"""Invitations: how an athlete gets an account that sees their own athlete.

No mail leaves the service. A coach asks for an invitation of one of their athletes, with the
email the athlete will sign in with, and gets a one-time link (`/invitations/<token>`) to hand
over; only the SHA-256 of its token is kept. Opening it, the athlete chooses a password: that
makes their athlete-role account, linked to the athlete. A link works once, for
INVITATION_LIFETIME_S; a new invitation of the same athlete replaces an unused one.
"""

from __future__ import annotations

import secrets
from datetime import timedelta

from sqlalchemy import delete, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import AthleteInvitation
from pacinglab.db.base import as_utc, utc_now
from pacinglab.errors import Conflict, NotFound
from pacinglab.users import service as users_service
from pacinglab.users.models import User

INVITATION_LIFETIME_S = 7 * 24 * 3600
INVITATION_TOKEN_BYTES = 32
INVITATION_PATH = "/invitations"
"""Where the dashboard opens an invitation: `/invitations/<token>`."""


def invite(
    *, db_session: Session, user: User, athlete_id: int, email: str
) -> tuple[AthleteInvitation, str]:
    """A new invitation of the athlete for `email`, by their coach `user`: the row and the
    token (shown once). NotFound/Forbidden as for changing the athlete; Conflict when the
    athlete already has an account or the email is registered."""
    athlete = athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="invite athletes"
    )
    if athlete.user_id is not None:
        raise Conflict(f"athlete {athlete.id} already has an account of their own")
    address = users_service.check_new_account(db_session=db_session, email=email, role="athlete")
    db_session.execute(
        delete(AthleteInvitation).where(
            AthleteInvitation.athlete_id == athlete.id, AthleteInvitation.accepted_at.is_(None)
        )
    )
    token = secrets.token_urlsafe(INVITATION_TOKEN_BYTES)
    now = utc_now()
    row = AthleteInvitation(
        athlete_id=athlete.id,
        email=address,
        token_hash=users_service.hash_token(token),
        created_by_id=user.id,
        created_at=now,
        expires_at=now + timedelta(seconds=INVITATION_LIFETIME_S),
    )
    db_session.add(row)
    db_session.flush()
    return row, token


def pending(*, db_session: Session, token: str) -> AthleteInvitation:
    """The unused, unexpired invitation of this token; NotFound for an unknown one, Conflict
    for one used or expired (each saying what to do)."""
    row = db_session.scalars(
        select(AthleteInvitation).where(
            AthleteInvitation.token_hash == users_service.hash_token(token.strip())
        )
    ).first()
    if row is None:
        raise NotFound(
            "no invitation has this link; check that it was copied whole, or ask your coach "
            "for a new one"
        )
    if row.accepted_at is not None:
        raise Conflict(f"this invitation was used already; sign in as {row.email}")
    if as_utc(row.expires_at) <= utc_now():
        raise Conflict(
            f"this invitation expired at {as_utc(row.expires_at):%Y-%m-%d %H:%M} UTC; ask your "
            "coach for a new one"
        )
    return row


def accept(*, db_session: Session, token: str, password_hash: str) -> User:
    """Use the invitation: make the athlete's account with this (already checked and hashed)
    password, link it to the athlete, and mark the invitation used. The new user."""
    row = pending(db_session=db_session, token=token)
    athlete = athletes_service.get_any(db_session=db_session, athlete_id=row.athlete_id)
    if athlete.user_id is not None:
        raise Conflict(f"athlete {athlete.id} already has an account of their own")
    try:
        user = users_service.create_with_hash(
            db_session=db_session, email=row.email, password_hash=password_hash, role="athlete"
        )
    except IntegrityError:  # the same link accepted twice at once: the other one won
        raise Conflict(f"this invitation was used already; sign in as {row.email}") from None
    athlete.user_id = user.id
    row.accepted_at = utc_now()
    db_session.flush()
    return user


def delete_used_and_expired(*, db_session: Session, limit: int) -> int:
    """Delete at most `limit` invitations that were used and have expired since (the reaper's
    periodic clean-up; an unused expired one stays, so that its link still says it expired);
    how many."""
    ids = list(
        db_session.scalars(
            select(AthleteInvitation.id)
            .where(
                AthleteInvitation.accepted_at.is_not(None),
                AthleteInvitation.expires_at <= utc_now(),
            )
            .order_by(AthleteInvitation.id)
            .limit(limit)
        )
    )
    if not ids:
        return 0
    result = db_session.execute(delete(AthleteInvitation).where(AthleteInvitation.id.in_(ids)))
    return int(result.rowcount or 0)
