"""Users, API tokens and athletes, through the services, on a migrated database."""

from __future__ import annotations

import hashlib

import pytest
from sqlalchemy import select
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.errors import AuthenticationFailed, Conflict, Forbidden, InputError, NotFound
from pacinglab.users import service as users_service
from pacinglab.users.models import ApiToken, User

from support.service import PASSWORD, SUBJECT_14, link_athlete_user


def test_email_is_unique_ignoring_case(db_session: Session, coach: User) -> None:
    assert coach.email == "coach@example.org"
    with pytest.raises(Conflict, match="already registered"):
        users_service.create(db_session=db_session, email="Coach@Example.ORG", password=PASSWORD)
    found = users_service.authenticate(
        db_session=db_session, email="  COACH@example.org", password=PASSWORD
    )
    assert found.id == coach.id


def test_password_is_kept_as_an_argon2_hash(db_session: Session, coach: User) -> None:
    stored = db_session.scalars(select(User.password_hash).where(User.id == coach.id)).one()
    assert stored.startswith("$argon2id$") and PASSWORD not in stored
    with pytest.raises(AuthenticationFailed, match="wrong email or password"):
        users_service.authenticate(db_session=db_session, email=coach.email, password="nope" * 3)
    with pytest.raises(AuthenticationFailed):
        users_service.authenticate(db_session=db_session, email="x@y.org", password=PASSWORD)


def test_short_password_and_bad_email_are_refused(db_session: Session) -> None:
    with pytest.raises(InputError, match="at least 10"):
        users_service.create(db_session=db_session, email="a@b.org", password="short")
    with pytest.raises(InputError, match="not an address"):
        users_service.create(db_session=db_session, email="not-an-email", password=PASSWORD)


def test_token_is_shown_once_and_stored_as_its_hash(db_session: Session, coach: User) -> None:
    row, token = users_service.create_token(db_session=db_session, user=coach, name="laptop")
    db_session.commit()
    assert row.token_hash == hashlib.sha256(token.encode()).hexdigest()
    stored = db_session.execute(select(ApiToken.__table__)).one()._mapping
    assert token not in [str(value) for value in stored.values()]
    assert row.last_used_at is None

    user = users_service.authenticate_token(db_session=db_session, token=token)
    db_session.commit()
    assert user.id == coach.id
    assert db_session.get(ApiToken, row.id).last_used_at is not None

    users_service.revoke_token(db_session=db_session, user=coach, token_id=row.id)
    db_session.commit()
    with pytest.raises(AuthenticationFailed, match="revoked"):
        users_service.authenticate_token(db_session=db_session, token=token)
    with pytest.raises(AuthenticationFailed):
        users_service.authenticate_token(db_session=db_session, token=token + "x")


def test_nobody_revokes_another_users_token(
    db_session: Session, coach: User, other_coach: User
) -> None:
    row, _ = users_service.create_token(db_session=db_session, user=coach, name="ci")
    with pytest.raises(NotFound):
        users_service.revoke_token(db_session=db_session, user=other_coach, token_id=row.id)


def test_athlete_profile_is_validated_and_history_recorded(
    db_session: Session, coach: User
) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="Sub 14", profile=SUBJECT_14
    )
    db_session.commit()
    assert athlete.profile["cp_w"] == 242.0 and athlete.profile["mass_kg"] == 70.0
    history = athletes_service.history(db_session=db_session, user=coach, athlete_id=athlete.id)
    assert {entry.key for entry in history.items} >= set(SUBJECT_14)
    # the numbers given are by hand; those left out (mass, CdA, ...) took their default
    sources = {entry.key: entry.source for entry in history.items}
    assert {key for key, source in sources.items() if source == "manual"} == set(SUBJECT_14)
    assert sources["mass_kg"] == sources["cda_m2"] == "default"

    athletes_service.update_profile(
        db_session=db_session, user=coach, athlete_id=athlete.id, changes={"cda_m2": 0.25}
    )
    db_session.commit()
    latest = athletes_service.history(
        db_session=db_session, user=coach, athlete_id=athlete.id, key="cda_m2"
    ).items[0]
    assert (latest.value, latest.source) == (0.25, "manual")


@pytest.mark.parametrize(
    ("change", "field"),
    [({"cp_w": 5000.0}, "cp_w"), ({"cda": 0.3}, "cda_m2"), ({"recovery_b_w": 250.0}, "recovery")],
)
def test_bad_profile_values_name_the_field(
    db_session: Session, coach: User, change: dict, field: str
) -> None:
    with pytest.raises(InputError, match=field):
        athletes_service.create(
            db_session=db_session, user=coach, name="x", profile={**SUBJECT_14, **change}
        )


def test_another_coachs_athlete_is_not_found(
    db_session: Session, coach: User, other_coach: User
) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="Mine", profile=SUBJECT_14
    )
    db_session.commit()
    with pytest.raises(NotFound, match="no athlete"):
        athletes_service.get(db_session=db_session, user=other_coach, athlete_id=athlete.id)
    with pytest.raises(NotFound):
        athletes_service.update_profile(
            db_session=db_session, user=other_coach, athlete_id=athlete.id, changes={"cp_w": 250}
        )
    page = athletes_service.list_athletes(db_session=db_session, user=other_coach)
    assert page.total == 0 and page.items == []


def test_athlete_user_sees_only_their_own_athlete_read_only(
    db_session: Session, coach: User
) -> None:
    own = athletes_service.create(
        db_session=db_session, user=coach, name="Rider", profile=SUBJECT_14
    )
    rider = link_athlete_user(db_session, coach, own.id, "RIDER@example.org")
    other = athletes_service.create(
        db_session=db_session, user=coach, name="Someone else", profile=SUBJECT_14
    )
    db_session.commit()
    assert own.user_id == rider.id
    assert athletes_service.get(db_session=db_session, user=rider, athlete_id=own.id).id == own.id
    with pytest.raises(NotFound):
        athletes_service.get(db_session=db_session, user=rider, athlete_id=other.id)
    assert [
        a.id for a in athletes_service.list_athletes(db_session=db_session, user=rider).items
    ] == [own.id]
    with pytest.raises(Forbidden, match="only a coach"):
        athletes_service.update_profile(
            db_session=db_session, user=rider, athlete_id=own.id, changes={"cp_w": 300}
        )
    with pytest.raises(Forbidden, match="only a coach can add athletes"):
        athletes_service.create(db_session=db_session, user=rider, name="Me", profile=SUBJECT_14)


def test_athletes_are_listed_by_name_in_pages(db_session: Session, coach: User) -> None:
    for name in ("Eve", "Bob", "Dan", "Ann", "Cat"):
        athletes_service.create(db_session=db_session, user=coach, name=name, profile=SUBJECT_14)
    db_session.commit()
    page = athletes_service.list_athletes(db_session=db_session, user=coach, limit=2, offset=2)
    assert [a.name for a in page.items] == ["Cat", "Dan"]
    assert (page.total, page.limit, page.offset) == (5, 2, 2)
    with pytest.raises(InputError, match="limit"):
        athletes_service.list_athletes(db_session=db_session, user=coach, limit=0)


def test_deleting_an_athlete_removes_their_history(db_session: Session, coach: User) -> None:
    athlete = athletes_service.create(
        db_session=db_session, user=coach, name="Gone", profile=SUBJECT_14
    )
    db_session.commit()
    athletes_service.delete(db_session=db_session, user=coach, athlete_id=athlete.id)
    db_session.commit()
    from pacinglab.athletes.models import ParameterChange

    assert db_session.scalars(select(ParameterChange)).all() == []
