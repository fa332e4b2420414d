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


def upgrade() -> None:
    with op.batch_alter_table("courses") as batch:
        batch.add_column(
            sa.Column("smoothing_m", sa.Float(), nullable=False, server_default="50.0")
        )
        batch.add_column(sa.Column("version_of_id", sa.Integer(), nullable=True))
        batch.create_foreign_key(
            "fk_courses_version_of_id_courses",
            "courses",
            ["version_of_id"],
            ["id"],
            ondelete="SET NULL",
        )
        batch.create_index("ix_courses_version_of_id", ["version_of_id"])
    with op.batch_alter_table("courses") as batch:
        batch.alter_column("smoothing_m", server_default=None)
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
    with op.batch_alter_table("courses") as batch:
        batch.drop_index("ix_courses_version_of_id")
        batch.drop_constraint("fk_courses_version_of_id_courses", type_="foreignkey")
        batch.drop_column("version_of_id")
        batch.drop_column("smoothing_m")
