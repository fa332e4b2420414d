"""The routers of the HTTP API, one per resource, gathered under `/api/v1`."""

from fastapi import APIRouter

from pacinglab.api.etag import ETagRoute
from pacinglab.api.links import API_PREFIX
from pacinglab.api.routes import (
    athletes,
    auth,
    courses,
    invitations,
    labtests,
    solve_options,
    solves,
    tokens,
    users,
    whatifs,
)

api_router = APIRouter(prefix=API_PREFIX, route_class=ETagRoute)
# what-ifs before solves: `/solves/whatif` is a literal path beside `/solves/{solve_id}`
for module in (
    auth,
    users,
    tokens,
    athletes,
    invitations,
    labtests,
    courses,
    whatifs,
    solves,
    solve_options,
):
    api_router.include_router(module.router)

__all__ = ["API_PREFIX", "api_router"]
