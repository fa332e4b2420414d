"""Ids and other whole numbers in paths, queries and bodies, each bounded so that no value can
reach the database that it cannot store.

An id of 2^63 or more made SQLite's driver raise OverflowError (a 500), and the id columns are
INTEGER, which PostgreSQL keeps in 32 bits ("integer out of range" from 2^31). Every id is
therefore declared from 1 to `MAX_ID` = 2^31 - 1, the range both databases hold, and a value
outside is refused with 422 by request validation, as the OpenAPI document says (`minimum`,
`maximum`). A page's `offset` may go to `MAX_OFFSET` = 2^63 - 1 (both take a 64-bit OFFSET).

A path segment that is not a whole number where an id belongs names no resource: the problem
handlers answer it as if no route had matched (`pacinglab.api.problems`), so `GET /solves/batch`
is a 405 of the batch route (`Allow: POST`), never a 422 about solve "batch".
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import Path, Query
from pydantic import Field

MAX_ID = 2**31 - 1
"""The largest id a row can have: a signed 32-bit integer (PostgreSQL's INTEGER)."""
MAX_OFFSET = 2**63 - 1
"""The largest offset of a page: a signed 64-bit integer."""


def _path_id(what: str) -> Any:
    return Path(ge=1, le=MAX_ID, description=f"The {what}'s id.")


AthleteId = Annotated[int, _path_id("athlete")]
CourseId = Annotated[int, _path_id("course")]
LabTestId = Annotated[int, _path_id("lab test")]
SolveId = Annotated[int, _path_id("solve")]
TokenId = Annotated[int, _path_id("token")]
WhatIfId = Annotated[int, _path_id("what-if run")]


def id_query(description: str) -> Any:
    """A query parameter holding an id (1 to MAX_ID)."""
    return Query(ge=1, le=MAX_ID, description=description)


RowId = Annotated[int, Field(ge=1, le=MAX_ID)]
"""An id in a request body."""
