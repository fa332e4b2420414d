"""What the browser tests share: the site the test server serves, the people seeded in it, the
screen sizes, and waiting for and taking screenshots of a page.

`PACINGLAB_SCREENSHOTS=1` makes `screenshot` write docs/screenshots/NAME-WIDTH.png.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import httpx

OTHER_COACH_EMAIL = "other.coach@example.org"
OTHER_PASSWORD = "another long passphrase"
RIDER_EMAIL = "rider@example.org"
ACCOUNT_EMAIL = "changes.password@example.org"
"""A coach of their own, whose password a test changes (the demo coach's sessions must last)."""
SCREENSHOT_DIR = Path(__file__).resolve().parents[2] / "docs" / "screenshots"
DESKTOP = {"width": 1440, "height": 900}
PHONE = {"width": 375, "height": 740}


@dataclass(frozen=True)
class Site:
    """The running test server and the people and things seeded in it."""

    base_url: str
    coach_email: str
    coach_password: str
    athlete_id: int
    course_id: int
    other_athlete_id: int
    token: str
    solve_id: int = 0


def session_cookies(site: Site, email: str, password: str) -> list[dict[str, str]]:
    """The session and CSRF cookies of one sign-in through the API."""
    answer = httpx.post(
        f"{site.base_url}/api/v1/auth/login", json={"email": email, "password": password}
    )
    assert answer.status_code == 200, answer.text
    return [{"name": k, "value": v, "url": site.base_url} for k, v in answer.cookies.items()]


def wait_until_drawn(page) -> None:
    """Wait until the screen has drawn: a heading, and nothing left loading."""
    page.locator("main h1").first.wait_for()
    page.locator("main .loading").wait_for(state="detached")


def screenshot(page, name: str, part: str | None = None) -> None:
    """With PACINGLAB_SCREENSHOTS=1: the page at 1440 and 375 px, as docs/screenshots PNGs;
    with `part` (a selector), that part of it only, as NAME-part-WIDTH.png."""
    if os.environ.get("PACINGLAB_SCREENSHOTS") != "1":
        return
    SCREENSHOT_DIR.mkdir(parents=True, exist_ok=True)
    for size in (DESKTOP, PHONE):
        page.set_viewport_size(size)
        page.wait_for_timeout(300)  # the charts' ResizeObserver redraws
        if part is None:
            page.screenshot(path=SCREENSHOT_DIR / f"{name}-{size['width']}.png", full_page=True)
        else:
            path = SCREENSHOT_DIR / f"{name}-part-{size['width']}.png"
            page.locator(part).first.screenshot(path=path)
    page.set_viewport_size(DESKTOP)
