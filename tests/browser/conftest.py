"""Fixtures of the browser tests: a real server, Debian's Chromium driven by Playwright.

The server is `pacinglab serve --port 0` (uvicorn on a free loopback port) on a temporary
SQLite database, seeded as `pacinglab seed` seeds it, plus a second coach with an athlete of
their own, whose account came by invitation. The browser is the system's Chromium (`apt-get
install chromium`, which `make test` does where it is missing); Playwright's own browser
download cannot work here. The tests skip, saying why, where Playwright or a Chromium cannot
be had.

Every page of a test runs with guards: each request must go to the test server (others are
aborted and reported), and a console error or an uncaught exception fails the test.
`PACINGLAB_SCREENSHOTS=1` makes `screenshot` write docs/screenshots/NAME-WIDTH.png.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest

from pacinglab.athletes import invitations
from pacinglab.athletes import service as athletes_service
from pacinglab.blobs import BlobStore
from pacinglab.db import make_engine, make_session_factory, transaction, upgrade_database
from pacinglab.seed import seed_demo
from pacinglab.settings import Settings
from pacinglab.users import service as users_service
from pacinglab.users.passwords import hash_password

from support.browser import (
    ACCOUNT_EMAIL,
    DESKTOP,
    OTHER_COACH_EMAIL,
    OTHER_PASSWORD,
    RIDER_EMAIL,
    Site,
    session_cookies,
)
from support.servers import environment, healthy_url, interrupt

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")

# Chromium reports each answer of 400 or more as a console error; the API's own refusals are
# what some tests provoke (a wrong password, a 422, a 404), so those are not the page's faults.
_API_REFUSAL = re.compile(r"Failed to load resource: the server responded with a status of 4\d\d")


def _chromium() -> str:
    for name in (os.environ.get("PACINGLAB_CHROMIUM"), *CHROMIUM_NAMES):
        if name and (path := shutil.which(name)):
            return path
    pytest.skip("no Chromium on this machine: `apt-get install chromium` (make browser)")


@pytest.fixture(scope="session")
def browser():
    """Debian's Chromium, headless, driven by Playwright."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("Playwright is not installed: pip install -r requirements.lock")
    executable = _chromium()
    with sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=executable, headless=True)
        yield launched
        launched.close()


def _seed(data_dir: Path) -> Site:
    settings = Settings(data_dir=data_dir, env="development")
    upgrade_database(settings)
    engine = make_engine(settings.url)
    lines: list[str] = []
    try:
        with transaction(make_session_factory(engine)) as db_session:
            demo = seed_demo(
                db_session=db_session, blob_store=BlobStore(settings.blob_dir), echo=lines.append
            )
            other = users_service.create(
                db_session=db_session, email=OTHER_COACH_EMAIL, password=OTHER_PASSWORD
            )
            users_service.create(
                db_session=db_session, email=ACCOUNT_EMAIL, password=OTHER_PASSWORD
            )
            theirs = athletes_service.create(
                db_session=db_session,
                user=other,
                name="Another coach's athlete",
                profile={"cp_w": 280.0, "awc_j": 20000.0},
            )
            _, invitation = invitations.invite(
                db_session=db_session, user=other, athlete_id=theirs.id, email=RIDER_EMAIL
            )
            invitations.accept(
                db_session=db_session, token=invitation, password_hash=hash_password(OTHER_PASSWORD)
            )
            coach = users_service.get(db_session=db_session, user_id=demo.coach_id)
            _, token = users_service.create_token(db_session=db_session, user=coach, name="tests")
    finally:
        engine.dispose()
    assert demo.password is not None, lines
    return Site(
        base_url="",
        coach_email=demo.coach_email,
        coach_password=demo.password,
        athlete_id=demo.athlete_id,
        course_id=demo.course_id,
        other_athlete_id=theirs.id,
        token=token,
    )


@pytest.fixture(scope="session")
def site(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Site]:
    """`pacinglab serve` on a free loopback port, on a seeded temporary database."""
    data_dir = tmp_path_factory.mktemp("browser-data")
    seeded = _seed(data_dir)
    env = environment(PACINGLAB_DATA_DIR=str(data_dir), PACINGLAB_ENV="development")
    log = data_dir / "server.log"
    command = [sys.executable, "-m", "pacinglab.cli", "serve", "--host", "127.0.0.1", "--port", "0"]
    with log.open("w") as stream:
        server = subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT, env=env)
    try:
        base_url = healthy_url(server, log)
        # A solve of the demo athlete on the demo course, queued now so that it is done by
        # the time a test opens it.
        queued = httpx.post(
            f"{base_url}/api/v1/solves",
            json={"athlete_id": seeded.athlete_id, "course_id": seeded.course_id},
            headers={"Authorization": f"Bearer {seeded.token}"},
        )
        assert queued.status_code == 202, queued.text
        yield replace(seeded, base_url=base_url, solve_id=queued.json()["id"])
    finally:
        interrupt(server)


@dataclass
class Guards:
    """What the page did that it must not: requests off the machine, console errors."""

    off_machine: list[str] = field(default_factory=list)
    console_errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)


@pytest.fixture
def guards() -> Guards:
    return Guards()


@pytest.fixture
def page(browser, site: Site, guards: Guards):
    """A fresh browser context (no cookies) at 1440 px, its requests and console watched."""
    context = browser.new_context(viewport=DESKTOP, base_url=site.base_url)

    def route(request_route):
        url = request_route.request.url
        guards.requests.append(url)
        if urlsplit(url).hostname == "127.0.0.1":
            request_route.continue_()
        else:
            guards.off_machine.append(url)
            request_route.abort()

    context.route("**/*", route)
    new_page = context.new_page()

    def console(message):
        if message.type == "error" and not _API_REFUSAL.match(message.text):
            guards.console_errors.append(f"{message.text} ({message.location.get('url')})")

    new_page.on("console", console)
    new_page.on("pageerror", lambda error: guards.console_errors.append(f"uncaught: {error}"))
    yield new_page
    context.close()
    assert guards.off_machine == [], "the page asked for something off the machine"
    assert guards.console_errors == [], "the page wrote errors to the console"
    assert guards.requests, "no request went through the guard"


@pytest.fixture(scope="session")
def coach_cookies(site: Site) -> list[dict[str, str]]:
    """The demo coach's session cookies."""
    return session_cookies(site, site.coach_email, site.coach_password)


@pytest.fixture
def coach_page(page, coach_cookies: list[dict[str, str]]):
    """`page`, signed in as the demo coach (the sign-in form has a test of its own)."""
    page.context.add_cookies(coach_cookies)
    return page
