"""Course versions and cancelled solves: a course's smoothing and the course it was made
from; a solve may be cancelled.

Revision ID: 0002_course_versions
Revises: 0001
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

JOB_STATUS_CHECK = "status IN ('queued', 'running', 'done', 'failed')"
SOLVE_STATUS_CHECK = "status IN ('queued', 'running', 'done', 'failed', 'cancelled')"

revision: str = "0002_course_versions"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


# The constraint's name goes through the metadata's naming convention, as in 0001 (which
# made it ck_solves_ck_solves_status): the same name finds it and makes its successor.


def upgrade() -> None:
    # Plain ADD COLUMN, never a batch copy of `courses`: on SQLite a copy drops the old table,
    # and with foreign keys on that deletes every solve on the course (ON DELETE CASCADE).
    # For the same reason `version_of_id` has no foreign key (SQLite adds none to an existing
    # table): the courses service clears it when the course it names is deleted.
    op.add_column(
        "courses", sa.Column("smoothing_m", sa.Float(), nullable=False, server_default="50")
    )
    op.add_column("courses", sa.Column("version_of_id", sa.Integer(), nullable=True))
    op.create_index("ix_courses_version_of_id", "courses", ["version_of_id"])
    with op.batch_alter_table("solves") as batch:
        batch.drop_constraint("ck_solves_status", type_="check")
        batch.create_check_constraint("ck_solves_status", SOLVE_STATUS_CHECK)


def downgrade() -> None:
    op.execute(
        "UPDATE solves SET status = 'failed', error = 'cancelled' WHERE status = 'cancelled'"
    )
    with op.batch_alter_table("solves") as batch:
        batch.drop_constraint("ck_solves_status", type_="check")
        batch.create_check_constraint("ck_solves_status", JOB_STATUS_CHECK)
    op.drop_index("ix_courses_version_of_id", table_name="courses")
    op.drop_column("courses", "version_of_id")
    op.drop_column("courses", "smoothing_m")
