"""Pages of a list: `?limit=&offset=` in, `{items, total, limit, offset}` out."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Generic, TypeVar

from fastapi import Depends, Query
from pydantic import BaseModel

from pacinglab.api.params import MAX_OFFSET
from pacinglab.db.pagination import DEFAULT_PAGE_LIMIT, MAX_PAGE_LIMIT
from pacinglab.db.pagination import Page as RowPage

T = TypeVar("T")


class Page(BaseModel, Generic[T]):
    """One page of a list: `items`, and `total` matching in all."""

    items: list[T]
    total: int
    limit: int
    offset: int


class PageParams(BaseModel):
    """The page asked for."""

    limit: int
    offset: int


def page_params(
    limit: Annotated[
        int, Query(ge=1, le=MAX_PAGE_LIMIT, description="How many items, at most.")
    ] = DEFAULT_PAGE_LIMIT,
    offset: Annotated[int, Query(ge=0, le=MAX_OFFSET, description="How many items to skip.")] = 0,
) -> PageParams:
    """The `limit` and `offset` query parameters."""
    return PageParams(limit=limit, offset=offset)


PageDep = Annotated[PageParams, Depends(page_params)]


def page_of(rows: RowPage[Any], read: Callable[[Any], T]) -> Page[T]:
    """A page of rows as a page of schemas, `read` turning each row into one."""
    return Page(
        items=[read(row) for row in rows.items],
        total=rows.total,
        limit=rows.limit,
        offset=rows.offset,
    )
