"""Import every ORM model, so that `Base.metadata` describes the whole schema."""

from __future__ import annotations

from sqlalchemy import MetaData

from pacinglab.db.base import Base


def load_models() -> MetaData:
    """The metadata of all tables (what the migrations must create)."""
    import pacinglab.athletes.models
    import pacinglab.blobs
    import pacinglab.courses.models
    import pacinglab.labtests.models
    import pacinglab.solves.models
    import pacinglab.users.models
    import pacinglab.whatifs.models  # noqa: F401

    return Base.metadata
