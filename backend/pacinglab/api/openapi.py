"""The OpenAPI document, with every error response a problem document.

Routes declare their error statuses with `error_responses`; the framework adds a 422 of its own
shape to routes with parameters. Here every 4xx and 5xx response of every operation is given
the `Problem` schema under `application/problem+json`, and the framework's validation-error
schemas, then unused, are dropped. Every operation that takes a body documents the 400 the
framework answers when the body cannot be parsed at all (bytes that are not UTF-8, say).
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from pacinglab.api.problems import PROBLEM_MEDIA_TYPE, Problem

PROBLEM_REF = "#/components/schemas/Problem"
_FRAMEWORK_SCHEMAS = ("HTTPValidationError", "ValidationError")


def problem_openapi(app: FastAPI) -> dict[str, Any]:
    """The app's OpenAPI document with problem documents for every error (module docstring)."""
    document = get_openapi(
        title=app.title,
        version=app.version,
        description=app.description,
        routes=app.routes,
    )
    schemas = document.setdefault("components", {}).setdefault("schemas", {})
    problem = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    schemas.update(problem.pop("$defs", {}))
    schemas["Problem"] = problem
    for path in document.get("paths", {}).values():
        for operation in path.values():
            if "requestBody" in operation:
                operation.setdefault("responses", {}).setdefault(
                    "400", {"description": "Bad Request: the request body could not be read."}
                )
            for code, response in operation.get("responses", {}).items():
                if str(code)[0] in "45":
                    response["content"] = {PROBLEM_MEDIA_TYPE: {"schema": {"$ref": PROBLEM_REF}}}
    text = repr(document["paths"])
    for name in _FRAMEWORK_SCHEMAS:
        if f"#/components/schemas/{name}'" not in text:
            schemas.pop(name, None)
    return document


def install_openapi(app: FastAPI) -> None:
    """Serve `problem_openapi(app)` at /openapi.json (computed once, on first request)."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = problem_openapi(app)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
