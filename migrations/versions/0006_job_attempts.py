"""Job attempts, fair turns and request keys: a lab test or solve counts the times a worker
started it (`attempts`), a user records when one of their jobs last started
(`jobs_served_at`, the Celery workers' round-robin), a solve carries the hash of its request
(`request_key`, indexed, for reusing an identical done solve), and browser sessions are
indexed by expiry (the reaper removes the expired ones).

Solves made before this revision keep `request_key` NULL: they are matched the old way, by
comparing their options, profile snapshot and provenance (`pacinglab.solves.service`).

Revision ID: 0006_job_attempts
Revises: 0005_solve_reruns
Create Date: 2026-12-22
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006_job_attempts"
down_revision: str | None = "0005_solve_reruns"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

JOB_TABLES = ("lab_tests", "solves")


def upgrade() -> None:
    for table in JOB_TABLES:
        op.add_column(
            table, sa.Column("attempts", sa.Integer(), nullable=False, server_default="0")
        )
    op.add_column("solves", sa.Column("request_key", sa.String(64), nullable=True))
    op.create_index("ix_solves_request_key", "solves", ["request_key"])
    op.add_column("users", sa.Column("jobs_served_at", sa.DateTime(timezone=True), nullable=True))
    op.create_index("ix_browser_sessions_expires_at", "browser_sessions", ["expires_at"])


def downgrade() -> None:
    # plain DROP COLUMNs (SQLite 3.35+ has them): a batch would copy `users`, and dropping the
    # old copy would cascade to every table that refers to it
    op.drop_index("ix_browser_sessions_expires_at", table_name="browser_sessions")
    op.drop_column("users", "jobs_served_at")
    op.drop_index("ix_solves_request_key", table_name="solves")
    op.drop_column("solves", "request_key")
    for table in JOB_TABLES:
        op.drop_column(table, "attempts")
