"""Limit/offset pages of a query, with the total count."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session

from pacinglab.errors import InputError

T = TypeVar("T")

MAX_PAGE_LIMIT = 200
DEFAULT_PAGE_LIMIT = 50


@dataclass(frozen=True)
class Page(Generic[T]):
    """One page of rows: `items`, and `total` rows matching in all."""

    items: list[T]
    total: int
    limit: int
    offset: int


def paginate(db_session: Session, query: Select[Any], *, limit: int, offset: int) -> Page[Any]:
    """Run `query` (already ordered) for one page; InputError for a limit or offset out of range."""
    if not 1 <= limit <= MAX_PAGE_LIMIT:
        raise InputError(f"limit = {limit} is outside 1–{MAX_PAGE_LIMIT}")
    if offset < 0:
        raise InputError(f"offset = {offset} is negative; the first page has offset 0")
    total = db_session.scalar(select(func.count()).select_from(query.order_by(None).subquery()))
    items = list(db_session.scalars(query.limit(limit).offset(offset)))
    return Page(items=items, total=int(total or 0), limit=limit, offset=offset)
