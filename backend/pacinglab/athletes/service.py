"""Athletes and who may see them.

A coach sees and changes the athletes they own. An athlete user sees only the athlete linked to
their account, read-only. Someone else's athlete is `NotFound` (its existence is not revealed);
an action the user's role does not allow on an athlete they can see is `Forbidden`.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from sqlalchemy import Select, false, select
from sqlalchemy.orm import Session

from pacinglab.athlete_profile import MODEL_NUMBERS, AthleteProfile, merged_profile, parse_athlete
from pacinglab.athletes.models import Athlete, ParameterChange
from pacinglab.db.pagination import DEFAULT_PAGE_LIMIT, Page, paginate
from pacinglab.errors import FieldError, Forbidden, InputError, NotFound
from pacinglab.text import clean_name
from pacinglab.users.models import User

CALIBRATION_HINT = (
    "give an estimate, then fit it from a 3MT: POST /athletes/{id}/tests with kind 3mt, "
    "then POST /tests/{id}/apply"
)
"""How to get a missing cp_w or awc_j, in the API's actions."""


def visible_athlete_ids(user: User) -> Select[tuple[int]]:
    """The ids of the athletes `user` may see, as a subquery for other domains' queries."""
    if user.role == "coach":
        return select(Athlete.id).where(Athlete.coach_id == user.id)
    return select(Athlete.id).where(Athlete.user_id == user.id)


def require_coach(user: User, action: str) -> None:
    """Forbidden unless `user` is a coach; `action` names what was refused."""
    if user.role != "coach":
        raise Forbidden(f"only a coach can {action}; ask your coach to do it")


def get(*, db_session: Session, user: User, athlete_id: int) -> Athlete:
    """An athlete `user` may see; NotFound otherwise."""
    athlete = db_session.get(Athlete, athlete_id)
    visible = athlete is not None and (
        athlete.coach_id == user.id if user.role == "coach" else athlete.user_id == user.id
    )
    if not visible:
        raise NotFound(f"no athlete {athlete_id} among the athletes you can see")
    return athlete


def get_for_change(*, db_session: Session, user: User, athlete_id: int, action: str) -> Athlete:
    """An athlete `user` may change: NotFound if they cannot see it, Forbidden if they can
    see it but are not its coach."""
    athlete = get(db_session=db_session, user=user, athlete_id=athlete_id)
    require_coach(user, action)
    return athlete


def profile_of(athlete: Athlete) -> AthleteProfile:
    """The athlete's stored profile, validated."""
    return parse_athlete(athlete.profile, source=f"athlete {athlete.id}")


def list_athletes(
    *, db_session: Session, user: User, limit: int = DEFAULT_PAGE_LIMIT, offset: int = 0
) -> Page[Athlete]:
    """The athletes `user` may see, by name."""
    query = (
        select(Athlete)
        .where(Athlete.id.in_(visible_athlete_ids(user)))
        .order_by(Athlete.name, Athlete.id)
    )
    return paginate(db_session, query, limit=limit, offset=offset)


def athlete_name(name: str) -> str:
    """`name` as an athlete's name is stored (`clean_name`); FieldError on `name` when it has
    not 1 to 200 characters once its invisible ones are gone."""
    cleaned = clean_name(name)
    if not cleaned or len(cleaned) > 200:
        raise FieldError(
            f"the athlete needs a name of 1 to 200 characters; this one has {len(cleaned)} once "
            "its invisible characters (control and format characters, such as a right-to-left "
            "override) are left out",
            loc=("name",),
        )
    return cleaned


def create(
    *,
    db_session: Session,
    user: User,
    name: str,
    profile: dict[str, Any],
) -> Athlete:
    """A new athlete of coach `user`, with a validated profile and its first history entries:
    a number given is `manual`, one left out takes its default (or none) as `default`.

    Raises Forbidden for a non-coach, InputError naming the first bad profile field. The
    athlete's own account comes by invitation (`pacinglab.athletes.invitations`).
    """
    require_coach(user, "add athletes")
    name = athlete_name(name)
    try:
        validated = parse_athlete(
            {**profile, "name": name}, source="athlete profile", calibration_hint=CALIBRATION_HINT
        )
    except FieldError as error:
        raise error.within("profile") from None
    athlete = Athlete(coach_id=user.id, name=name, profile=validated.to_dict())
    db_session.add(athlete)
    db_session.flush()
    not_given = {key for key in MODEL_NUMBERS if profile.get(key) is None}
    _record(
        db_session, athlete, validated.to_dict(), source="manual", user=user, defaults=not_given
    )
    return athlete


def update_profile(
    *, db_session: Session, user: User, athlete_id: int, changes: dict[str, Any]
) -> Athlete:
    """Change profile keys by hand (None clears an optional one) and record the changes."""
    athlete = get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="change a profile"
    )
    return set_parameters(db_session=db_session, athlete=athlete, values=changes, user=user)


def set_parameters(
    *,
    db_session: Session,
    athlete: Athlete,
    values: dict[str, Any],
    user: User | None = None,
    lab_test_id: int | None = None,
) -> Athlete:
    """Merge `values` into the athlete's profile after validating the result, and add a
    history entry per changed number (source `lab_test` when `lab_test_id` is given, and
    `default` for a number emptied, None, which goes back to its default). A fitted value
    changed without its standard error (typed in) loses the one stored beside it."""
    merged = merged_profile(athlete.profile, values)
    if values.get("name") is not None:
        athlete.name = athlete_name(str(values["name"]))
    merged["name"] = athlete.name
    try:
        validated = parse_athlete(
            merged, source="athlete profile", calibration_hint=CALIBRATION_HINT
        ).to_dict()
    except FieldError as error:
        if lab_test_id is not None:  # the values are a test's, not a field of the request
            raise InputError(str(error)) from None
        raise
    changed = {k: v for k, v in validated.items() if athlete.profile.get(k) != v}
    athlete.profile = validated
    source = "manual" if lab_test_id is None else "lab_test"
    emptied = {key for key, value in values.items() if value is None}
    _record(
        db_session,
        athlete,
        changed,
        source=source,
        user=user,
        lab_test_id=lab_test_id,
        defaults=emptied,
    )
    db_session.flush()
    return athlete


def get_any(*, db_session: Session, athlete_id: int) -> Athlete:
    """The athlete with this id, whoever may see them (for an invitation being accepted)."""
    athlete = db_session.get(Athlete, athlete_id)
    if athlete is None:
        raise NotFound(f"no athlete {athlete_id}; the coach may have deleted them")
    return athlete


def delete(*, db_session: Session, user: User, athlete_id: int) -> None:
    """Delete an athlete with their tests, solves and history."""
    athlete = get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="delete athletes"
    )
    db_session.delete(athlete)
    db_session.flush()


def history(
    *,
    db_session: Session,
    user: User,
    athlete_id: int,
    key: str | None = None,
    limit: int = DEFAULT_PAGE_LIMIT,
    offset: int = 0,
) -> Page[ParameterChange]:
    """The athlete's parameter history, newest first, optionally of one key."""
    get(db_session=db_session, user=user, athlete_id=athlete_id)
    query = select(ParameterChange).where(ParameterChange.athlete_id == athlete_id)
    if key is not None:
        # no key holds NUL, and PostgreSQL cannot even compare a text that does
        query = query.where(ParameterChange.key == key if "\x00" not in key else false())
    query = query.order_by(ParameterChange.id.desc())
    return paginate(db_session, query, limit=limit, offset=offset)


def _record(
    db_session: Session,
    athlete: Athlete,
    values: dict[str, Any],
    *,
    source: str,
    user: User | None,
    lab_test_id: int | None = None,
    defaults: Collection[str] = (),
) -> None:
    """A history entry per number of `values`, from `source`; those of `defaults` were not
    given and are the profile's default (source `default`, no lab test). The standard errors
    stored beside the fitted values are not history of their own."""
    for key in MODEL_NUMBERS:
        if key in values:
            default = key in defaults
            db_session.add(
                ParameterChange(
                    athlete_id=athlete.id,
                    key=key,
                    value=values[key],
                    source="default" if default else source,
                    lab_test_id=None if default else lab_test_id,
                    created_by_id=user.id if user is not None else None,
                )
            )
