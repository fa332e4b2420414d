"""A course stored before its summary measured the steepest climb and descent over 100 m gets
them now, once, from its stored profile: `summary.steepest_climb_100m` and
`summary.steepest_descent_100m` (`pacinglab.physics.course.steepest_grades`, fractions). A
profile that lost a number, or has fewer than two points, gets null for both. The downgrade
leaves the keys: the code before this revision ignores them.

Revision ID: 0014_steepest_over_100m
Revises: 0013_three_minute_test_refusals
Create Date: 2026-12-25
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

from pacinglab.physics.course import steepest_grades

revision: str = "0014_steepest_over_100m"
down_revision: str | None = "0013_three_minute_test_refusals"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

COURSES = sa.table(
    "courses",
    sa.column("id", sa.Integer),
    sa.column("profile", sa.JSON),
    sa.column("summary", sa.JSON),
)
KEYS = ("steepest_climb_100m", "steepest_descent_100m")


def _steepest(profile: object) -> tuple[float | None, float | None]:
    """The two grades of a stored profile; None for both where it does not read."""
    if not isinstance(profile, dict):
        return None, None
    distance_m, elevation_m = profile.get("distance_m"), profile.get("elevation_m")
    numbers = (distance_m, elevation_m)
    if not all(isinstance(values, list) for values in numbers) or len(distance_m) != len(
        elevation_m
    ):
        return None, None
    if not all(isinstance(x, int | float) and math.isfinite(x) for x in distance_m + elevation_m):
        return None, None
    climb, descent = steepest_grades(distance_m, elevation_m)
    if not (math.isfinite(climb) and math.isfinite(descent)):
        return None, None
    return climb, descent


def upgrade() -> None:
    bind = op.get_bind()
    rows = bind.execute(sa.select(COURSES.c.id, COURSES.c.profile, COURSES.c.summary)).all()
    for row_id, profile, summary in rows:
        if not isinstance(summary, dict) or all(key in summary for key in KEYS):
            continue
        climb, descent = _steepest(profile)
        bind.execute(
            sa.update(COURSES)
            .where(COURSES.c.id == row_id)
            .values(summary={**summary, KEYS[0]: climb, KEYS[1]: descent})
        )


def downgrade() -> None:
    """Nothing to undo: the keys are ignored before this revision."""
