"""Profile values never given say so: an athlete's history entry may come from the profile's
default (`source` `default`), besides by hand (`manual`) and from a lab test (`lab_test`).

Adding an athlete recorded every number of the profile as entered by hand, those left out
too, with the default they took. This revision marks those: an athlete's first entry of a
number (the one made when the athlete was added), by hand, whose value is the default the
profile had then (rider 70 kg, bike 8 kg, CdA 0.32 m², Crr 0.004, drivetrain efficiency 1.0,
air density 1.225 kg/m³), becomes `default`; so does every entry by hand without a value (an
optional number left out or emptied). A default typed in by hand when the athlete was added
cannot be told apart from one left out, and is marked `default` too (the value is the same).
A later entry by hand of a default's value (typed, or emptied to go back to the default)
stays `manual`: the two cannot be told apart either.

On SQLite the history table is copied to change its CHECK constraint; the copy keeps
`AUTOINCREMENT` and the largest id the table ever gave (`sqlite_sequence`), as
`0008_ids_never_reused` made them. No other table refers to it, so dropping the old copy
deletes nothing else.

The downgrade makes the `default` entries `manual` again, as they were before.

Revision ID: 0009_default_values
Revises: 0008_ids_never_reused
Create Date: 2026-12-25
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0009_default_values"
down_revision: str | None = "0008_ids_never_reused"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

TABLE = "athlete_parameter_history"
CHECK = "ck_athlete_parameter_history_source"
"""Its name before the naming convention, as 0002_course_versions refers to a CHECK."""
WITH_DEFAULT = "source IN ('manual', 'lab_test', 'default')"
WITHOUT_DEFAULT = "source IN ('manual', 'lab_test')"
DEFAULTS = {
    "mass_kg": 70.0,
    "bike_mass_kg": 8.0,
    "cda_m2": 0.32,
    "crr": 0.004,
    "drivetrain_efficiency": 1.0,
    "air_density_kg_m3": 1.225,
}
"""The defaults of `pacinglab.athlete_profile.AthleteProfile` when this revision was written."""


def upgrade() -> None:
    _replace_check(WITH_DEFAULT)
    firsts = f'SELECT min(id) FROM {TABLE} GROUP BY athlete_id, "key"'
    for key, default in DEFAULTS.items():
        op.execute(
            sa.text(
                f"UPDATE {TABLE} SET source = 'default' WHERE source = 'manual' "
                f'AND "key" = :key AND value = :default AND id IN ({firsts})'
            ).bindparams(key=key, default=default)
        )
    op.execute(f"UPDATE {TABLE} SET source = 'default' WHERE source = 'manual' AND value IS NULL")


def downgrade() -> None:
    op.execute(f"UPDATE {TABLE} SET source = 'manual' WHERE source = 'default'")
    _replace_check(WITHOUT_DEFAULT)


def _replace_check(condition: str) -> None:
    """The history's source CHECK made `condition`; on SQLite by a copy of the table that
    keeps its AUTOINCREMENT and its sequence."""
    sqlite = op.get_context().dialect.name == "sqlite"
    if sqlite:
        given = op.get_bind().scalar(
            sa.text("SELECT seq FROM sqlite_sequence WHERE name = :t"), {"t": TABLE}
        )
    options = {"table_kwargs": {"sqlite_autoincrement": True}} if sqlite else {}
    with op.batch_alter_table(TABLE, **options) as batch:
        batch.drop_constraint(CHECK, type_="check")
        batch.create_check_constraint(CHECK, condition)
    if sqlite and given is not None:
        op.execute(
            sa.text("UPDATE sqlite_sequence SET seq = max(seq, :given) WHERE name = :t").bindparams(
                given=given, t=TABLE
            )
        )
