"""The OpenAPI document: every route declares its answers, errors as problem documents."""

from __future__ import annotations

import re

import pytest

from pacinglab.api import create_app
from pacinglab.settings import Settings

API = "/api/v1"
PROBLEM = {"application/problem+json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
PUBLIC = {
    ("post", f"{API}/auth/login"),
    ("post", f"{API}/invitations/accept"),
    ("get", "/healthz"),
    ("get", API),
}


@pytest.fixture(scope="module")
def document(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The OpenAPI document (made without starting the app: no database is touched)."""
    settings = Settings(data_dir=tmp_path_factory.mktemp("openapi"))
    return create_app(settings).openapi()


def operations(document: dict):
    for path, item in document["paths"].items():
        for method, operation in item.items():
            yield method, path, operation


def test_every_route_declares_its_responses(document: dict) -> None:
    seen = list(operations(document))
    # 40 API routes that need credentials, sign-in, accepting an invitation, the index, healthz
    assert len(seen) == 44
    for method, path, operation in seen:
        name = f"{method.upper()} {path}"
        responses = operation["responses"]
        assert operation.get("summary") and operation.get("description"), name
        success = [code for code in responses if code.startswith("2")]
        assert len(success) == 1, name
        if success[0] != "204":
            content = responses[success[0]]["content"]
            assert any("schema" in media for media in content.values()), name
        errors = [code for code in responses if code[0] in "45"]
        assert "500" in errors, name
        for code in errors:
            assert responses[code]["content"] == PROBLEM, f"{name} {code}"
        if (method, path) not in PUBLIC:
            assert "401" in errors, name
            assert {"HTTPBearer": []} in operation["security"], name
            assert {"APIKeyCookie": []} in operation["security"], name
        if "{" in path:
            assert {"404", "422"} <= set(errors), name
        if operation.get("requestBody") or operation.get("parameters"):
            assert "422" in errors, name
        if method == "get" and path.startswith(f"{API}/"):
            assert "304" in responses, name
        if method in ("post", "patch", "delete") and (method, path) not in PUBLIC:
            assert "403" in errors, name  # a role refused, or a cookie write without CSRF


def test_the_framework_validation_schema_is_replaced(document: dict) -> None:
    schemas = document["components"]["schemas"]
    assert "HTTPValidationError" not in schemas
    assert set(schemas["Problem"]["required"]) == {"title", "status"}
    assert "errors" in schemas["Problem"]["properties"]


def test_the_plan_says_what_its_rows_are(document: dict) -> None:
    plan = document["paths"][f"{API}/solves/{{solve_id}}/plan"]["get"]
    assert "distance_m,power_w,speed_mps,time_s,w_j,mode" in plan["description"]
    assert re.search(
        r"speed, elapsed\s+time and W' balance at the step's start", plan["description"]
    )
    assert set(plan["responses"]["200"]["content"]) == {
        "application/json",
        "text/csv",
        "application/vnd.ant.fit",
        "application/gpx+xml",
        "application/xml",
        "text/plain",
        "text/html",
    }
    assert "FTP = CP" in plan["description"]
    protocol = document["paths"][f"{API}/athletes/{{athlete_id}}/protocols/{{name}}"]["get"]
    assert "CP4 = CP + AWC/240" in protocol["description"]
