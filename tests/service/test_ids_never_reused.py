"""An id, once given, is never given again: a row made after the newest row of its table was
deleted gets a larger id, so a bookmarked `/solves/3` never shows another athlete's solve.

PostgreSQL's sequences never go back; SQLite's tables carry `AUTOINCREMENT` (migration
`0008_ids_never_reused`, and the models' `sqlite_autoincrement`), without which SQLite gives
the largest id in the table plus one, the deleted row's id again.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from datetime import timedelta
from pathlib import Path

from sqlalchemy import Integer
from sqlalchemy.orm import Session

from pacinglab.athletes.models import Athlete, AthleteInvitation, ParameterChange
from pacinglab.blobs import Blob
from pacinglab.courses.models import Course
from pacinglab.db import make_engine, upgrade_database
from pacinglab.db.base import Base, utc_now
from pacinglab.db.registry import load_models
from pacinglab.labtests.models import LabTest
from pacinglab.settings import Settings
from pacinglab.solves.models import Solve
from pacinglab.users.models import ApiToken, BrowserSession, User
from pacinglab.whatifs.models import WhatIfRun

SHA256 = "ab" * 32


def row_makers(db_session: Session) -> dict[str, Callable[[], Base]]:
    """A function per table with an integer id that makes a new, valid row of it, on parents
    (a coach, a file, an athlete, a course, a lab test) committed here."""
    serial = itertools.count()
    coach = User(email="coach@example.org", password_hash="x", role="coach")
    blob = Blob(sha256=SHA256, size_bytes=1)
    db_session.add_all([coach, blob])
    db_session.flush()
    athlete = Athlete(coach_id=coach.id, name="Sub 14", profile={})
    course = Course(
        owner_id=coach.id,
        name="Hill",
        filename="hill.csv",
        blob_sha256=SHA256,
        length_m=2000.0,
        climbing_m=10.0,
        summary={},
        profile={},
    )
    db_session.add_all([athlete, course])
    db_session.flush()
    test = LabTest(athlete_id=athlete.id, kind="3mt", filename="3mt.fit", blob_sha256=SHA256)
    db_session.add(test)
    db_session.commit()
    later = utc_now() + timedelta(days=1)

    def unique() -> str:
        return f"{next(serial):064x}"

    return {
        "users": lambda: User(
            email=f"{unique()[-8:]}@example.org", password_hash="x", role="coach"
        ),
        "api_tokens": lambda: ApiToken(user_id=coach.id, name="ci", token_hash=unique()),
        "browser_sessions": lambda: BrowserSession(
            user_id=coach.id, id_hash=unique(), csrf_token="c", expires_at=later
        ),
        "athletes": lambda: Athlete(coach_id=coach.id, name="Sub 14", profile={}),
        "athlete_parameter_history": lambda: ParameterChange(
            athlete_id=athlete.id, key="cp_w", value=242.0, source="manual"
        ),
        "athlete_invitations": lambda: AthleteInvitation(
            athlete_id=athlete.id, email="a@example.org", token_hash=unique(), expires_at=later
        ),
        "courses": lambda: Course(
            owner_id=coach.id,
            name="Hill",
            filename="hill.csv",
            blob_sha256=SHA256,
            length_m=2000.0,
            climbing_m=10.0,
            summary={},
            profile={},
            version_of_id=course.id,
        ),
        "lab_tests": lambda: LabTest(
            athlete_id=athlete.id, kind="3mt", filename="3mt.fit", blob_sha256=SHA256
        ),
        "solves": lambda: Solve(
            athlete_id=athlete.id, course_id=course.id, options={}, athlete_profile={}
        ),
        "whatif_runs": lambda: WhatIfRun(
            athlete_id=athlete.id,
            course_id=course.id,
            options={},
            vary=[],
            athlete_profile={},
            rows_total=1,
        ),
    }


def ids_after_deleting_the_newest(db_session: Session) -> dict[str, tuple[int, int]]:
    """For every table with an integer id: two rows made, the newer deleted, one more made;
    the deleted row's id and the new row's."""
    makers = row_makers(db_session)
    tables_with_ids = {
        table.name
        for table in load_models().sorted_tables
        if [type(column.type) for column in table.primary_key.columns] == [Integer]
    }
    assert set(makers) == tables_with_ids  # a new table gets a maker here
    ids = {}
    for table, make in makers.items():
        db_session.add_all([make(), newest := make()])
        db_session.commit()
        deleted_id = newest.id
        db_session.delete(newest)
        db_session.commit()
        db_session.add(again := make())
        db_session.commit()
        ids[table] = (deleted_id, again.id)
    return ids


def assert_never_reused(ids: dict[str, tuple[int, int]]) -> None:
    """No table gave a deleted id again: each new row has the deleted one's id plus one."""
    reused = {table: new for table, (deleted, new) in ids.items() if new <= deleted}
    assert reused == {}, f"ids given again (table: id): {reused}"
    assert all(new == deleted + 1 for deleted, new in ids.values()), ids


def test_a_deleted_rows_id_is_never_given_again(settings: Settings) -> None:
    """On the migrated database, each table's new row gets the deleted one's id plus one: the
    first two rows were 1 and 2 (the parents' tables one further), so the third is 3, not 2."""
    upgrade_database(settings)
    engine = make_engine(settings.url)
    with Session(engine) as db_session:
        ids = ids_after_deleting_the_newest(db_session)
    engine.dispose()
    assert_never_reused(ids)


def test_a_database_made_from_the_models_never_gives_an_id_again(tmp_path: Path) -> None:
    """`Base.metadata.create_all` on SQLite (as some tests make their database) keeps ids as
    the migrated database does: the models declare `sqlite_autoincrement`."""
    engine = make_engine(f"sqlite:///{tmp_path / 'models.db'}")
    load_models().create_all(engine)
    with Session(engine) as db_session:
        ids = ids_after_deleting_the_newest(db_session)
    engine.dispose()
    assert_never_reused(ids)
