"""Solve reruns: a solve may be the rerun of an earlier one (`rerun_of_solve_id`).

Revision ID: 0005_solve_reruns
Revises: 0004_job_leases
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0005_solve_reruns"
down_revision: str | None = "0004_job_leases"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    # A plain ADD COLUMN without a foreign key, as `courses.version_of_id` (0002_course_versions):
    # the solves service clears it when the solve it names is deleted.
    op.add_column("solves", sa.Column("rerun_of_solve_id", sa.Integer(), nullable=True))
    op.create_index("ix_solves_rerun_of_solve_id", "solves", ["rerun_of_solve_id"])


def downgrade() -> None:
    op.drop_index("ix_solves_rerun_of_solve_id", table_name="solves")
    with op.batch_alter_table("solves") as batch:
        batch.drop_column("rerun_of_solve_id")
