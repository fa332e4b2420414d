"""The dashboard's page at its bookmarkable paths, the 404 page, the vendored scripts served
from their packages, the offline API documentation and the Content-Security-Policy."""

from __future__ import annotations

import html
import json
import re
from collections.abc import Iterator
from pathlib import Path

import plotly
import pytest

from pacinglab.api import create_app
from pacinglab.api.pages import (
    CONTENT_SECURITY_POLICY,
    DASHBOARD_PATHS,
    DOCS_ASSETS_PATH,
    PLOTLY_JS_PATH,
)
from pacinglab.settings import Settings

from support.api import TestClient

PAGE_PATHS = [
    "/",
    "/athletes/7",
    "/tests/7",
    "/courses",
    "/courses/7",
    "/solves/7",
    "/solves/new",
    "/account",
    "/invitations/Zx3-_kq",
]
APP_JS = Path(__file__).resolve().parents[2] / "frontend" / "js" / "app.js"
NOT_PAGES = ["/nowhere", "/athletes", "/athletes/seven", "/solves/7/plan", "/tests", "/x.html"]
PROBLEM_PATHS = ["/api/v1/nowhere", "/static/nowhere.js", "/docs/nowhere", "/healthz/x"]


@pytest.fixture
def client(tmp_path: Path) -> Iterator[TestClient]:
    """The application on an SQLite file (pages do not depend on the database)."""
    with TestClient(create_app(Settings(env="development", data_dir=tmp_path))) as test_client:
        yield test_client


@pytest.mark.parametrize("path", PAGE_PATHS)
def test_each_bookmarkable_path_answers_the_dashboard(client: TestClient, path: str):
    answer = client.get(path)
    assert answer.status_code == 200
    assert answer.headers["content-type"] == "text/html; charset=utf-8"
    assert '<script type="module" src="/static/js/app.js"></script>' in answer.text
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


@pytest.mark.parametrize("path", NOT_PAGES)
def test_any_other_path_answers_404_with_the_same_page(client: TestClient, path: str):
    answer = client.get(path)
    assert answer.status_code == 404
    assert answer.text == client.get("/").text
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


@pytest.mark.parametrize("path", PROBLEM_PATHS)
def test_the_services_own_paths_still_answer_problem_documents(client: TestClient, path: str):
    answer = client.get(path)
    assert answer.status_code == 404
    assert answer.headers["content-type"] == "application/problem+json"
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY


def test_a_write_to_an_unknown_api_path_is_still_a_404_problem(client: TestClient):
    answer = client.post("/api/v1/nowhere")
    assert answer.status_code == 404
    assert answer.json()["detail"].startswith("no route /api/v1/nowhere")


def test_the_page_has_no_inline_script_and_names_plotly_by_its_version(client: TestClient):
    page = client.get("/").text
    scripts = re.findall(r"<script[^>]*>(.*?)</script>", page, flags=re.S)
    assert scripts == [""], "every script is a file (script-src 'self')"
    assert not re.search(r"\son[a-z]+=", page), "no inline event handlers"
    assert re.search(r"https?://", page) is None, "nothing from another machine"
    assert f'content="{PLOTLY_JS_PATH}"' in page


def test_plotly_is_served_from_the_plotly_package_under_its_version(client: TestClient):
    version = plotly.offline.get_plotlyjs_version()
    assert f"/static/vendor/plotly-{version}.min.js" == PLOTLY_JS_PATH
    answer = client.get(PLOTLY_JS_PATH)
    assert answer.status_code == 200
    bundled = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    assert answer.content == bundled.read_bytes()
    assert "immutable" in answer.headers["cache-control"]


@pytest.mark.parametrize(
    ("path", "assets"),
    [
        ("/docs", ["swagger-ui.css", "swagger-ui-bundle.js", "/static/docs/swagger-init.js"]),
        ("/redoc", ["redoc.standalone.js"]),
    ],
)
def test_the_api_documentation_pages_load_only_local_files(
    client: TestClient, path: str, assets: list[str]
):
    answer = client.get(path)
    assert answer.status_code == 200
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert re.search(r"https?://", answer.text) is None
    sources = re.findall(r'(?:src|href)="([^"]+)"', answer.text)
    for asset in assets:
        [source] = [s for s in sources if s.endswith(asset)]
        assert client.get(source).status_code == 200, source
    assert re.findall(r"<script[^>]*>(.*?)</script>", answer.text, flags=re.S) == [""] * len(
        re.findall(r"<script", answer.text)
    )


def test_redoc_is_served_without_its_one_off_machine_address(client: TestClient):
    script = client.get(f"{DOCS_ASSETS_PATH}/redoc.standalone.js").text
    assert "cdn.redoc.ly" not in script
    assert len(script) > 1_000_000  # the whole bundle, not a stand-in


def test_the_page_is_given_its_paths_and_has_a_screen_for_each(client: TestClient):
    """The one list of paths is the server's: the page reads it from its meta element, and
    app.js's `SCREENS` has a screen for each name (the invitation's is drawn before sign-in)."""
    page = client.get("/").text
    given = re.search(r'<meta name="pacinglab-pages" content="([^"]*)">', page)
    assert given is not None
    assert json.loads(html.unescape(given.group(1))) == DASHBOARD_PATHS
    screens = re.search(r"const SCREENS = \{(.*?)\};", APP_JS.read_text(), flags=re.S)
    assert screens is not None
    names = set(re.findall(r'^\s*"?([a-z-]+)"?\s*[:,]', screens.group(1), flags=re.M))
    assert names == set(DASHBOARD_PATHS.values()) - {"invitation"}
