"""The solve options described: what the new-solve form shows of each option of a solve."""

from __future__ import annotations

from fastapi import APIRouter

from pacinglab.api.deps import CurrentUser
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.problems import error_responses
from pacinglab.solves.options import OPTIONS_DESCRIPTION, SolveOptionsDescription

router = APIRouter(
    prefix="/solve-options",
    tags=["solves"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.get(
    "",
    response_model=SolveOptionsDescription,
    responses=NOT_MODIFIED,
    summary="Describe the solve options",
)
def describe_solve_options(_user: CurrentUser) -> SolveOptionsDescription:
    """Every key a solve's `options` takes (`POST /solves`), in a stable order: its label
    and SI unit, its range (`minimum`, `maximum`; null where the athlete or the course bound
    it), its `default`, a line of help, its `type` (`choices` for a switch or a choice) and its
    group of the new-solve form (`groups`, in the form's order). The same ranges refuse a
    value with 422 at `["body", "options", key]`."""
    return OPTIONS_DESCRIPTION
