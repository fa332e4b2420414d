"""A 3MT analysed before its refusal checks were stored with its fit gets them now, once:
`result.refusals`, the sentences of `three_minute_test_refusals` for the stored fit (empty
when it is a 3MT), so that reading or applying the test no longer checks it again.

Only done 3MTs whose result is a JSON object without a `refusals` list are written; a result
whose fit does not read is given the reason it does not (`stored_fit_refusals`). The
downgrade leaves the key: the code before this revision ignores it.

Revision ID: 0013_three_minute_test_refusals
Revises: 0012_solve_constant_power
Create Date: 2026-12-25
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

from pacinglab.physiology.three_minute_test import stored_fit_refusals

revision: str = "0013_three_minute_test_refusals"
down_revision: str | None = "0012_solve_constant_power"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

LAB_TESTS = sa.table(
    "lab_tests",
    sa.column("id", sa.Integer),
    sa.column("kind", sa.String),
    sa.column("status", sa.String),
    sa.column("result", sa.JSON),
)


def upgrade() -> None:
    bind = op.get_bind()
    rows = bind.execute(
        sa.select(LAB_TESTS.c.id, LAB_TESTS.c.result).where(
            LAB_TESTS.c.kind == "3mt", LAB_TESTS.c.status == "done"
        )
    ).all()
    for row_id, result in rows:
        if not isinstance(result, dict) or isinstance(result.get("refusals"), list):
            continue
        fit = result.get("fit")
        refusals = stored_fit_refusals(fit if isinstance(fit, dict) else {})
        bind.execute(
            sa.update(LAB_TESTS)
            .where(LAB_TESTS.c.id == row_id)
            .values(result={**result, "refusals": list(refusals)})
        )


def downgrade() -> None:
    """Nothing to undo: the key is ignored before this revision."""
