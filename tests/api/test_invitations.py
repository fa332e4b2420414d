"""An athlete's account comes by their coach's one-time invitation link: shown once, stored
hashed, expiring; accepting it sets the password, links the athlete and signs in."""

from __future__ import annotations

from datetime import timedelta

from sqlalchemy import select

from pacinglab.athletes.invitations import INVITATION_LIFETIME_S
from pacinglab.athletes.models import AthleteInvitation
from pacinglab.db.base import as_utc, utc_now
from pacinglab.jobs.runtime import Runtime
from pacinglab.users import service as users_service

from support.api import PASSWORD, SUBJECT_14, make_person

API = "/api/v1"


def _athlete(client, coach) -> int:
    made = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=coach.headers
    )
    assert made.status_code == 201, made.text
    return made.json()["id"]


def _invite(client, coach, athlete_id: int, email: str = "rider@example.org"):
    return client.post(
        f"{API}/athletes/{athlete_id}/invitations", json={"email": email}, headers=coach.headers
    )


def _token(invited) -> str:
    return invited.json()["url"].rsplit("/", 1)[1]


def test_the_invited_athlete_sets_a_password_and_sees_their_athlete(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id = _athlete(client, coach)
    invited = _invite(client, coach, athlete_id, "  Rider@Example.org ")
    assert invited.status_code == 201, invited.text
    body = invited.json()
    assert body["url"].startswith("http://testserver/invitations/")
    assert (body["athlete_id"], body["email"]) == (athlete_id, "rider@example.org")
    token = _token(invited)
    with runtime.session_factory() as db_session:
        row = db_session.scalars(select(AthleteInvitation)).one()
        # only the token's SHA-256 is kept; it expires 7 days after it was made
        assert row.token_hash == users_service.hash_token(token) != token
        lifetime = as_utc(row.expires_at) - as_utc(row.created_at)
        assert lifetime == timedelta(seconds=INVITATION_LIFETIME_S) == timedelta(days=7)
    # the dashboard page opens at the link's path
    assert client.get(f"/invitations/{token}").status_code == 200

    accept = f"{API}/invitations/accept"
    weak = client.post(accept, json={"token": token, "password": "aaaaaaaaaaaa"})
    assert weak.status_code == 422
    assert weak.json()["errors"][0]["loc"] == ["body", "password"]
    assert "one character repeated" in weak.json()["detail"]
    accepted = client.post(accept, json={"token": token, "password": PASSWORD})
    assert accepted.status_code == 200, accepted.text
    assert accepted.json()["user"]["email"] == "rider@example.org"
    assert accepted.json()["user"]["role"] == "athlete"
    # signed in by the same answer: the athlete sees their athlete, read-only
    listed = client.get(f"{API}/athletes").json()
    assert [a["id"] for a in listed["items"]] == [athlete_id]
    csrf = {"X-CSRF-Token": accepted.json()["csrf_token"]}
    refused = client.patch(f"{API}/athletes/{athlete_id}", json={"cp_w": 300}, headers=csrf)
    assert refused.status_code == 403
    # the link works once; the athlete signs in with the password chosen
    client.cookies.clear()
    again = client.post(accept, json={"token": token, "password": PASSWORD})
    assert again.status_code == 409
    assert "used already; sign in as rider@example.org" in again.json()["detail"]
    signed_in = client.post(
        f"{API}/auth/login", json={"email": "rider@example.org", "password": PASSWORD}
    )
    assert signed_in.status_code == 200
    # the athlete has an account now: no second invitation
    assert _invite(client, coach, athlete_id, "someone@example.org").status_code == 409


def test_an_expired_or_replaced_link_no_longer_works(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id = _athlete(client, coach)
    first = _token(_invite(client, coach, athlete_id))
    second = _token(_invite(client, coach, athlete_id))
    accept = f"{API}/invitations/accept"
    # a new invitation of the same athlete replaces the unused one
    replaced = client.post(accept, json={"token": first, "password": PASSWORD})
    assert replaced.status_code == 404
    assert "no invitation has this link" in replaced.json()["detail"]
    with runtime.session_factory() as db_session:
        row = db_session.scalars(select(AthleteInvitation)).one()
        row.expires_at = utc_now() - timedelta(seconds=1)
        db_session.commit()
    expired = client.post(accept, json={"token": second, "password": PASSWORD})
    assert expired.status_code == 409
    assert "expired" in expired.json()["detail"]
    assert "ask your coach for a new one" in expired.json()["detail"]
    with runtime.session_factory() as db_session:
        assert users_service.get_by_email(db_session=db_session, email="rider@example.org") is None


def test_only_the_athletes_coach_invites_and_a_registered_email_is_refused(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    other = make_person(runtime, "other@example.org")
    athlete_id = _athlete(client, coach)
    assert _invite(client, other, athlete_id).status_code == 404  # not theirs to see
    taken = _invite(client, coach, athlete_id, "other@example.org")
    assert taken.status_code == 409
    assert "already registered" in taken.json()["detail"]
    malformed = _invite(client, coach, athlete_id, "not-an-address")
    assert malformed.status_code == 422


def test_the_old_athlete_email_field_is_refused_with_what_to_do(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    make_person(runtime, "rider@example.org", role="athlete")
    answer = client.post(
        f"{API}/athletes",
        json={"name": "Sub 14", "profile": SUBJECT_14, "athlete_email": "rider@example.org"},
        headers=coach.headers,
    )
    assert answer.status_code == 422
    assert "POST /athletes/{id}/invitations" in answer.json()["detail"]
