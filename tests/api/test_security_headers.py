"""Every answer carries the security headers: API, pages, static files, documentation,
problems, and an unhandled error's 500; HSTS in production only. (The real server, without
`server: uvicorn`: tests/test_cli_operator.py.)"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from pacinglab.api import create_app
from pacinglab.api.security import CONTENT_SECURITY_POLICY
from pacinglab.settings import Settings

from support.api import TestClient

PATHS = [
    "/",
    "/invitations/some-token",
    "/nowhere",
    "/api/v1",
    "/api/v1/users/me",  # 401
    "/api/v1/nowhere",  # 404 problem
    "/healthz",
    "/docs",
    "/openapi.json",
    "/static/css/app.css",
    "/static/nowhere.js",
]
PRODUCTION_KEY = "Qm7vT2xZp9LwR4cYh8NbJ3sKd6FgU1eA"


def _client(settings: Settings) -> TestClient:
    app = create_app(settings)

    @app.get("/boom", include_in_schema=False)
    def boom() -> None:
        raise RuntimeError("a fault of the service")

    return TestClient(app, raise_server_exceptions=False)


@pytest.fixture
def development(tmp_path: Path) -> Iterator[TestClient]:
    with _client(Settings(env="development", data_dir=tmp_path)) as client:
        yield client


@pytest.mark.parametrize("path", [*PATHS, "/boom"])
def test_every_answer_carries_the_security_headers(development: TestClient, path: str):
    answer = development.get(path)
    if path == "/boom":
        assert answer.status_code == 500  # the unhandled error's answer, outside the routes
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert answer.headers["x-content-type-options"] == "nosniff"
    assert answer.headers["referrer-policy"] == "no-referrer"
    assert "strict-transport-security" not in answer.headers  # development is plain HTTP


@pytest.mark.parametrize("path", ["/", "/api/v1/users/me", "/static/css/app.css", "/boom"])
def test_production_adds_strict_transport_security(tmp_path: Path, path: str):
    settings = Settings(env="production", data_dir=tmp_path, secret_key=PRODUCTION_KEY)
    with _client(settings) as client:
        answer = client.get(path)
    assert answer.headers["strict-transport-security"] == "max-age=31536000; includeSubDomains"
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


@pytest.mark.parametrize("path", [*PATHS, "/boom"])
def test_head_answers_as_get_with_the_security_headers_and_no_body(
    development: TestClient, path: str
):
    """HEAD on the API, pages, static files and problems: GET's status and headers, no body."""
    got, head = development.get(path), development.head(path)
    assert head.status_code == got.status_code != 405
    assert head.content == b""
    without_date = {k: v for k, v in got.headers.items() if k != "date"}
    assert {k: v for k, v in head.headers.items() if k != "date"} == without_date
    assert head.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert head.headers["x-content-type-options"] == "nosniff"
    assert head.headers["referrer-policy"] == "no-referrer"


def test_head_on_a_path_without_get_is_405_naming_head_in_its_words(development: TestClient):
    answer = development.head("/api/v1/auth/login")  # POST only
    assert answer.status_code == 405
    assert answer.headers["allow"] == "POST"
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert answer.content == b""


def test_a_405_on_a_get_path_names_head_beside_get(development: TestClient):
    answer = development.post("/healthz")
    assert answer.status_code == 405
    assert answer.headers["allow"] == "GET, HEAD"
    assert answer.json()["detail"] == "POST is not allowed on /healthz; it allows GET, HEAD"
