"""What-if runs: the table of seconds that small changes of an athlete or the day are worth,
computed by the job queue like a solve (`whatif_runs`).

Revision ID: 0007_whatif_runs
Revises: 0006_job_attempts
Create Date: 2026-12-22
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007_whatif_runs"
down_revision: str | None = "0006_job_attempts"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

STATUS_CHECK = "status IN ('queued', 'running', 'done', 'failed', 'cancelled')"


def _timestamp(name: str, *, nullable: bool = True) -> sa.Column:
    return sa.Column(name, sa.DateTime(timezone=True), nullable=nullable)


def upgrade() -> None:
    op.create_table(
        "whatif_runs",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("athlete_id", sa.Integer(), nullable=False),
        sa.Column("course_id", sa.Integer(), nullable=False),
        sa.Column("options", sa.JSON(), nullable=False),
        sa.Column("vary", sa.JSON(), nullable=False),
        sa.Column("athlete_profile", sa.JSON(), nullable=False),
        sa.Column("progress", sa.Float(), nullable=False),
        sa.Column("rows_done", sa.Integer(), nullable=False),
        sa.Column("rows_total", sa.Integer(), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("result", sa.JSON(), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
        sa.Column("created_by_id", sa.Integer(), nullable=True),
        sa.Column("attempts", sa.Integer(), nullable=False, server_default="0"),
        _timestamp("created_at", nullable=False),
        _timestamp("started_at"),
        _timestamp("finished_at"),
        _timestamp("lease_until"),
        _timestamp("heartbeat_at"),
        _timestamp("enqueued_at"),
        sa.CheckConstraint(STATUS_CHECK, name="ck_whatif_runs_status"),
        sa.CheckConstraint("progress >= 0 AND progress <= 1", name="ck_whatif_runs_progress"),
        sa.CheckConstraint(
            "rows_done >= 0 AND rows_done <= rows_total", name="ck_whatif_runs_rows_done"
        ),
        sa.ForeignKeyConstraint(
            ["athlete_id"],
            ["athletes.id"],
            name="fk_whatif_runs_athlete_id_athletes",
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["course_id"],
            ["courses.id"],
            name="fk_whatif_runs_course_id_courses",
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["created_by_id"],
            ["users.id"],
            name="fk_whatif_runs_created_by_id_users",
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name="pk_whatif_runs"),
    )
    op.create_index("ix_whatif_runs_athlete_id", "whatif_runs", ["athlete_id"])
    op.create_index("ix_whatif_runs_course_id", "whatif_runs", ["course_id"])
    op.create_index("ix_whatif_runs_status", "whatif_runs", ["status"])


def downgrade() -> None:
    op.drop_table("whatif_runs")
