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
    solves,
    tokens,
    users,
)

api_router = APIRouter(prefix=API_PREFIX, route_class=ETagRoute)
for module in (auth, users, tokens, athletes, invitations, labtests, courses, solves):
    api_router.include_router(module.router)

__all__ = ["API_PREFIX", "api_router"]
