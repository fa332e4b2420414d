"""Job leases: a running lab test or solve holds a lease its worker renews (`lease_until`,
`heartbeat_at`), and a queued one records when it was last enqueued (`enqueued_at`).

Revision ID: 0004_job_leases
Revises: 0003_sessions_invitations
Create Date: 2026-12-15
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004_job_leases"
down_revision: str | None = "0003_sessions_invitations"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

JOB_TABLES = ("lab_tests", "solves")
COLUMNS = ("lease_until", "heartbeat_at", "enqueued_at")


def upgrade() -> None:
    for table in JOB_TABLES:
        with op.batch_alter_table(table) as batch:
            for column in COLUMNS:
                batch.add_column(sa.Column(column, sa.DateTime(timezone=True), nullable=True))


def downgrade() -> None:
    for table in JOB_TABLES:
        with op.batch_alter_table(table) as batch:
            for column in reversed(COLUMNS):
                batch.drop_column(column)
