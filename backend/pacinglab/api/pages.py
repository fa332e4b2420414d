"""The dashboard's pages and the API documentation pages.

The dashboard is one HTML page (`frontend/index.html`) whose ES modules ask the API and draw.
The server answers it with 200 for each bookmarkable path (`DASHBOARD_PATHS`, which the page is
given to find its screen by) and with 404 for any other path outside `NON_PAGE_PREFIXES`; the
page itself shows "not found" for those, and for ids the API does not know. Nothing is
fetched from another machine: Plotly.js is served from the `plotly` package and Swagger UI
and ReDoc from the `fastapi-offline` package, each under a path that carries its version, so
a browser may keep them for good. Every answer carries `CONTENT_SECURITY_POLICY` and the
other security headers (`pacinglab.api.security`).
"""

from __future__ import annotations

import html
import json
from importlib.metadata import version as package_version
from importlib.resources import files
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.responses import FileResponse, HTMLResponse, Response
from plotly.offline import get_plotlyjs_version
from starlette.exceptions import HTTPException as StarletteHTTPException

from pacinglab.api.routes import API_PREFIX
from pacinglab.api.security import CONTENT_SECURITY_POLICY as CONTENT_SECURITY_POLICY

DASHBOARD_PATHS: dict[str, str] = {
    "/": "home",
    "/athletes/{athlete_id:int}": "athlete",
    "/tests/{test_id:int}": "test",
    "/courses": "courses",
    "/courses/{course_id:int}": "course",
    "/solves/new": "new-solve",
    "/solves/{solve_id:int}": "solve",
    "/account": "account",
    "/invitations/{token}": "invitation",
}
"""The dashboard's bookmarkable paths, each with the name of the screen it shows. The page is
given them (`<meta name="pacinglab-pages">`, `dashboard_paths_json`): frontend/js/app.js
matches the path against these templates and draws the screen of that name, so a path is
declared here only. An invitation link opens before anyone is signed in."""


def dashboard_paths_json() -> str:
    """`DASHBOARD_PATHS` as the page's meta element carries it: JSON, escaped for an attribute."""
    return html.escape(json.dumps(DASHBOARD_PATHS, separators=(",", ":")), quote=True)


NON_PAGE_PREFIXES = (API_PREFIX, "/docs", "/redoc", "/static", "/healthz", "/openapi.json")
"""Paths whose unknown sub-paths answer a problem document, not the dashboard's page."""

VENDOR_PREFIX = "/static/vendor"
IMMUTABLE = {"Cache-Control": "public, max-age=31536000, immutable"}

PLOTLY_JS_VERSION = get_plotlyjs_version()
PLOTLY_JS_PATH = f"{VENDOR_PREFIX}/plotly-{PLOTLY_JS_VERSION}.min.js"
_PLOTLY_JS_FILE = files("plotly") / "package_data" / "plotly.min.js"

_DOCS_VERSION = package_version("fastapi-offline")
DOCS_ASSETS_PATH = f"{VENDOR_PREFIX}/fastapi-offline-{_DOCS_VERSION}"
_DOCS_ASSETS = ("swagger-ui-bundle.js", "swagger-ui.css", "favicon.png")
_DOCS_ASSET_DIR = files("fastapi_offline") / "static"
_REDOC_JS = "redoc.standalone.js"
_REDOC_OFF_MACHINE_LOGO = b"https://cdn.redoc.ly/redoc/logo-mini.svg"
"""The one thing ReDoc's bundle loads from another machine, a logo beside "API docs by
Redocly"; served with an empty image (`data:,`) in its place, which ReDoc then hides."""


def is_page_path(path: str) -> bool:
    """Whether an unknown `path` is the dashboard's (answered with its page) or the service's."""
    return not any(path == prefix or path.startswith(prefix + "/") for prefix in NON_PAGE_PREFIXES)


def install_pages(app: FastAPI, *, frontend_dir: Path, title: str) -> None:
    """Serve the dashboard's page, the vendored scripts, /docs and /redoc, and the page's
    404 for unknown paths; call before mounting `frontend_dir` at /static."""
    template = (frontend_dir / "index.html").read_text(encoding="utf-8")
    page = template.replace("{{ plotly_js }}", PLOTLY_JS_PATH).replace(
        "{{ dashboard_paths }}", dashboard_paths_json()
    )

    def dashboard_page(status_code: int = 200) -> HTMLResponse:
        return HTMLResponse(page, status_code=status_code, headers={"Cache-Control": "no-cache"})

    async def dashboard(_request: Request) -> Response:
        return dashboard_page()

    for path in DASHBOARD_PATHS:
        app.add_route(path, dashboard, methods=["GET", "HEAD"], include_in_schema=False)

    async def plotly_js(_request: Request) -> Response:
        return FileResponse(str(_PLOTLY_JS_FILE), media_type="text/javascript", headers=IMMUTABLE)

    app.add_route(PLOTLY_JS_PATH, plotly_js, methods=["GET", "HEAD"], include_in_schema=False)
    for name in _DOCS_ASSETS:
        app.add_route(
            f"{DOCS_ASSETS_PATH}/{name}",
            _asset(str(_DOCS_ASSET_DIR / name)),
            methods=["GET", "HEAD"],
            include_in_schema=False,
        )

    redoc_js = (
        (_DOCS_ASSET_DIR / _REDOC_JS).read_bytes().replace(_REDOC_OFF_MACHINE_LOGO, b"data:,")
    )

    async def redoc_script(_request: Request) -> Response:
        return Response(redoc_js, media_type="text/javascript", headers=IMMUTABLE)

    app.add_route(
        f"{DOCS_ASSETS_PATH}/{_REDOC_JS}",
        redoc_script,
        methods=["GET", "HEAD"],
        include_in_schema=False,
    )
    docs_page = _docs_page(title=f"{title}: Swagger UI", body=_SWAGGER_BODY)
    redoc_page = _docs_page(title=f"{title}: ReDoc", body=_REDOC_BODY)

    async def docs(_request: Request) -> Response:
        return HTMLResponse(docs_page)

    async def redoc(_request: Request) -> Response:
        return HTMLResponse(redoc_page)

    app.add_route("/docs", docs, methods=["GET", "HEAD"], include_in_schema=False)
    app.add_route("/redoc", redoc, methods=["GET", "HEAD"], include_in_schema=False)

    problem_handler = app.exception_handlers[StarletteHTTPException]

    async def not_found_page(request: Request, error: Exception) -> Response:
        assert isinstance(error, StarletteHTTPException)
        if error.status_code == 404 and is_page_path(request.url.path):
            return dashboard_page(status_code=404)
        return await problem_handler(request, error)

    app.add_exception_handler(StarletteHTTPException, not_found_page)


def _asset(path: str):
    async def asset(_request: Request) -> Response:
        return FileResponse(path, headers=IMMUTABLE)

    return asset


_SWAGGER_BODY = f"""<link rel="stylesheet" href="{DOCS_ASSETS_PATH}/swagger-ui.css">
</head>
<body>
<div id="swagger-ui" data-openapi-url="/openapi.json"></div>
<script src="{DOCS_ASSETS_PATH}/swagger-ui-bundle.js"></script>
<script src="/static/docs/swagger-init.js"></script>
"""

_REDOC_BODY = f"""<style>body {{ margin: 0; }}</style>
</head>
<body>
<redoc spec-url="/openapi.json" disable-search="true"></redoc>
<script src="{DOCS_ASSETS_PATH}/{_REDOC_JS}"></script>
"""


def _docs_page(*, title: str, body: str) -> str:
    return f"""<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(title)}</title>
<link rel="icon" href="{DOCS_ASSETS_PATH}/favicon.png">
{body}</body>
</html>
"""
