"""Where the API's resources live: the prefix, and the `Location` of a resource just made.

`201 Created` and `202 Accepted` answers that make one resource carry `Location: /api/v1/...`,
a path relative to the server (RFC 9110 §10.2.2), where the new resource can be read.
"""

from __future__ import annotations

from typing import Any

from fastapi import Response

API_PREFIX = "/api/v1"


def set_location(response: Response, path: str) -> None:
    """Point the answer's `Location` at `path` under API_PREFIX (e.g. `/solves/7`)."""
    response.headers["Location"] = f"{API_PREFIX}{path}"


def located(status_code: int, what: str) -> dict[int | str, dict[str, Any]]:
    """The OpenAPI description of the `Location` header of a `status_code` answer."""
    header = {"description": f"where {what} can be read", "schema": {"type": "string"}}
    return {status_code: {"headers": {"Location": header}}}
