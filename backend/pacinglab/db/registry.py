"""Import every ORM model, so that `Base.metadata` describes the whole schema: the blob store's
table and each domain's `pacinglab/<domain>/models.py`, found by their place (a new domain
needs no line here)."""

from __future__ import annotations

import importlib
from pathlib import Path

from sqlalchemy import MetaData

from pacinglab.db.base import Base

PACKAGE_DIR = Path(__file__).resolve().parent.parent


def load_models() -> MetaData:
    """The metadata of all tables (what the migrations must create)."""
    importlib.import_module("pacinglab.blobs")
    for models in sorted(PACKAGE_DIR.glob("*/models.py")):
        importlib.import_module(f"pacinglab.{models.parent.name}.models")
    return Base.metadata
