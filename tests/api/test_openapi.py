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
    # 46 API routes that need credentials, sign-in, accepting an invitation, the index, healthz
    assert len(seen) == 50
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
    # the warning of a recovery that refills the tank comes in a header the document names
    assert set(protocol["responses"]["200"]["headers"]) == {"PacingLab-FTP", "PacingLab-Notes"}
    assert "cannot hold a 3-minute all-out effort" in " ".join(protocol["description"].split())


def _schema(document: dict, schema: dict) -> dict:
    """`schema`, its `$ref` (or the one non-null branch of an `anyOf`) followed."""
    branches = [branch for branch in schema.get("anyOf", [schema]) if branch != {"type": "null"}]
    assert len(branches) == 1, schema
    reference = branches[0].get("$ref")
    if reference is None:
        return branches[0]
    return document["components"]["schemas"][reference.rsplit("/", 1)[1]]


def _named_from(document: dict, name: str) -> set[str]:
    """The component `name` and every component its schema names, at any depth."""
    named, todo = set(), [name]
    while todo:
        current = todo.pop()
        if current not in named:
            named.add(current)
            text = repr(document["components"]["schemas"][current])
            todo.extend(re.findall(r"#/components/schemas/(\w+)", text))
    return named


def test_a_solve_result_is_the_typed_solution_document(document: dict) -> None:
    """`SolveRead.result` names every key of `PacingSolution.to_dict()` (the
    `pacinglab.solver.result` docstring) and of `SolveRequest.solution_document` (`wind`), each
    with its type and a description with its unit, and takes no key it does not name."""
    result = _schema(
        document, document["components"]["schemas"]["SolveRead"]["properties"]["result"]
    )
    properties = result.get("properties", {})
    assert set(properties) == {
        "format", "version", "distance_m", "power_w", "speed_mps", "w_j", "time_s", "mode",
        "total_time_s", "dp_time_s", "preset", "grid", "start", "solve_time_s", "compile_s",
        "notes", "provenance", "constraint", "insights", "speed_limits", "finish_band_s",
        "finish_uncertainty", "wind",
    }, result  # fmt: skip
    assert result["additionalProperties"] is False
    assert properties["total_time_s"]["type"] == "number"
    assert properties["total_time_s"]["description"].endswith(", s.")
    assert properties["power_w"]["items"] == {"type": "number"}
    optional = {
        "compile_s", "provenance", "constraint", "insights", "speed_limits", "finish_band_s",
        "finish_uncertainty", "wind",
    }  # fmt: skip
    assert set(result["required"]) == set(properties) - optional
    for name, schema in properties.items():  # its own, or that of the object it names
        assert schema.get("description") or _schema(document, schema).get("description"), name
    constraint = _schema(document, properties["constraint"])
    for name in ("coarse_sweeps", "method"):  # absent from solves stored before them
        assert name not in constraint["required"]
    assert set(constraint["properties"]) == {
        "reserve_j", "max_avg_power_w", "target_time_s", "work_weight_s_per_j", "method", "sweeps",
        "coarse_sweeps", "fastest_time_s", "reserve_left_j", "average_power_w", "work_j",
        "finish_time_s",
    }  # fmt: skip
    start = _schema(document, properties["start"])
    assert set(start["properties"]) == {"distance_m", "v_mps", "w_j", "elapsed_s"}
    assert start["properties"]["v_mps"]["description"].endswith(", m/s.")
    provenance = _schema(document, properties["provenance"])
    course = _schema(document, provenance["properties"]["course"])
    assert set(course["properties"]) == {"id", "name", "length_m", "points", "sha256"}
    athlete = _schema(document, provenance["properties"]["athlete"])
    assert {"cp_w", "awc_j", "cda_m2", "cp_se_w"} <= set(athlete["properties"])
    assert "cp_se_w" not in athlete["required"]  # absent from solves stored before it
    band = _schema(document, properties["finish_band_s"])
    assert (band["minItems"], band["maxItems"], band["items"]) == (2, 2, {"type": "number"})
    uncertainty = _schema(document, properties["finish_uncertainty"])
    term = _schema(document, uncertainty["properties"]["terms"]["items"])
    assert set(term["properties"]) == {"parameter", "value", "sd", "unit", "s_per_unit", "seconds"}
    undescribed = [
        f"{name}.{key}"
        for name in _named_from(document, "SolutionDocument")
        for key, field in document["components"]["schemas"][name]["properties"].items()
        if not (field.get("description") or _schema(document, field).get("description"))
    ]
    assert not undescribed, undescribed
    wind = _schema(document, properties["wind"])
    summary = _schema(document, wind["properties"]["summary"])
    assert "strongest_headwind" in summary["properties"]
