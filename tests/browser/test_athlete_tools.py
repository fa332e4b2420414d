"""The athlete page's invitation, test protocols and P_GET, and the solve page's route
downloads, in a real browser against a real server (fixtures in conftest.py).

PACINGLAB_SCREENSHOTS=1 writes the athlete page with an invitation link at 1440 and 375 px
(docs/screenshots/athlete-invitation-*.png), with P_GET refused next to its field
(athlete-p-get-error-*.png) and with the interval test's choices (athlete-protocols-*.png)."""

from __future__ import annotations

import re
import time
import xml.etree.ElementTree as ET

import httpx

from support.browser import DESKTOP, PHONE, Site, screenshot, wait_until_drawn
from support.course_rides import write_course

PASSWORD = "saddle chain summit dawn"


def _new_athlete(site: Site, name: str, profile: dict) -> dict:
    answer = httpx.post(
        f"{site.base_url}/api/v1/athletes",
        json={"name": name, "profile": profile},
        headers={"Authorization": f"Bearer {site.token}"},
    )
    assert answer.status_code == 201, answer.text
    return answer.json()


def _section(page, heading: str):
    return page.locator("section", has=page.get_by_role("heading", name=heading, exact=True))


def test_an_invitation_shows_a_link_once_that_signs_the_athlete_in(coach_page, browser, site: Site):
    page = coach_page
    page.context.grant_permissions(["clipboard-read", "clipboard-write"])
    athlete = _new_athlete(site, "Rider to invite", {"cp_w": 250.0, "awc_j": 15000.0})
    page.goto(f"/athletes/{athlete['id']}")
    wait_until_drawn(page)
    account = _section(page, "The athlete's account")
    assert "has no account yet" in account.inner_text()
    # a malformed address: the API's refusal next to the field
    page.get_by_label("Email").fill("not-an-address")
    page.get_by_role("button", name="Invite the athlete").click()
    message = page.locator('[data-field="email"] .error-message')
    message.wait_for()
    assert "is not an address like name@example.org" in message.inner_text()
    assert page.locator(".error-summary").is_visible()
    assert page.locator("#invitation-url").count() == 0

    page.get_by_label("Email").fill("invited.on.the.page@example.org")
    page.get_by_role("button", name="Invite the athlete").click()
    link = page.get_by_label("Invitation link")
    link.wait_for()
    url = link.input_value()
    assert re.fullmatch(rf"{re.escape(site.base_url)}/invitations/[A-Za-z0-9_-]{{40,}}", url)
    made = page.locator(".invitation-made").inner_text()
    assert "Invitation for invited.on.the.page@example.org" in made
    assert "no mail is sent" in made and "shown only this once" in made
    # valid 7 days (docs/api.md): the expiry shown is the date a week from today
    week_on = time.strftime("%-d %b %Y", time.gmtime(time.time() + 7 * 24 * 3600))
    assert f"until {week_on}" in made, made
    page.get_by_role("button", name="Copy the link").click()
    page.get_by_text("Copied.").wait_for()
    assert page.evaluate("navigator.clipboard.readText()") == url
    assert page.locator(".error-summary").count() == 0  # the earlier refusal is cleared
    screenshot(page, "athlete-invitation")
    page.set_viewport_size(PHONE)
    assert page.evaluate("document.documentElement.scrollWidth") <= PHONE["width"]
    page.set_viewport_size(DESKTOP)

    # the athlete, in a browser of their own, opens the link and chooses a password
    theirs = browser.new_context(viewport=PHONE, base_url=site.base_url)
    try:
        rider = theirs.new_page()
        rider.goto(url)
        rider.get_by_label("Choose a password").fill(PASSWORD)
        rider.get_by_role("button", name="Make my account").click()
        rider.get_by_role("link", name="Rider to invite").wait_for()
        assert rider.get_by_text("invited.on.the.page@example.org").is_visible()
        rider.get_by_role("link", name="Rider to invite").click()
        rider.get_by_role("heading", name="Profile", exact=True).wait_for()
        assert rider.get_by_role("button", name="Invite the athlete").count() == 0
    finally:
        theirs.close()
    # their password signs them in from now on
    login = httpx.post(
        f"{site.base_url}/api/v1/auth/login",
        json={"email": "invited.on.the.page@example.org", "password": PASSWORD},
    )
    assert login.status_code == 200 and login.json()["user"]["role"] == "athlete"

    page.reload()
    wait_until_drawn(page)
    assert "has an account of their own" in _section(page, "The athlete's account").inner_text()
    assert page.get_by_role("button", name="Invite the athlete").count() == 0


def test_the_3mt_downloads_as_zwo_with_its_180_s_all_out(coach_page, site: Site):
    page = coach_page
    page.goto(f"/athletes/{site.athlete_id}")
    wait_until_drawn(page)
    protocols = _section(page, "Test protocols")
    # Subject 14: CP 242 W, the FTP that the ZWO and MRC files' fractions are of
    assert "FTP = CP: set the trainer's FTP to 242 W" in protocols.inner_text()
    # ERG and MRC set the trainer's power and cannot hold the all-out: FIT and ZWO only
    links = protocols.locator('[data-protocol="3mt"] a').all_inner_texts()
    assert links == ["FIT workout", "ZWO (Zwift)"]
    assert "a gear that gives about 242 W at your preferred cadence" in protocols.inner_text()
    with page.expect_download() as download:
        protocols.locator('[data-protocol="3mt"]').get_by_role("link", name="ZWO (Zwift)").click()
    # saved under the athlete's name as given (filename*, which the browser prefers)
    assert download.value.suggested_filename == "Subject 14 (Table II)_3mt.zwo"
    workout = ET.parse(download.value.path()).getroot()
    steps = [(step.tag, step.get("Duration")) for step in workout.find("workout")]
    # 10 min warm-up, the 3 min all-out with the trainer free (no target), 5 min cool-down
    assert steps == [("SteadyState", "600"), ("FreeRide", "180"), ("SteadyState", "300")]
    assert "FTP = CP = 242 W" in workout.findtext("description")


def test_p_get_w_is_refused_next_to_its_field_then_saved_and_opens_the_interval_test(
    coach_page, site: Site
):
    page = coach_page
    athlete = _new_athlete(site, "Rider without P_GET", {"cp_w": 250.0, "awc_j": 15000.0})
    page.goto(f"/athletes/{athlete['id']}")
    wait_until_drawn(page)
    protocols = _section(page, "Test protocols")
    # no P_GET: the API's explanation instead of links that would answer 422, and the 80 W
    # recovery, which needs none
    refusal = protocols.locator('[data-refusal="interval"]')
    assert "need the athlete's P_GET" in refusal.inner_text()
    assert "Enter P_GET (W) in the profile form above" in refusal.inner_text()
    options = protocols.get_by_label("Recovery power").locator("option").all_inner_texts()
    assert options == ["80 W"]
    links = protocols.locator('a[href*="/protocols/interval"]')
    assert links.count() == 2
    assert all("recovery=80w" in href for href in links.evaluate_all("a => a.map(x => x.href)"))

    page.get_by_text("Edit the profile").click()
    label = "Power at the gas exchange threshold (P_GET) (W)"
    page.get_by_label(label).fill("300")
    page.get_by_role("button", name="Save profile").click()
    message = page.locator('[data-field="p_get_w"] .error-message')
    message.wait_for()
    assert "p_get_w = 300 W is not below cp_w = 250 W" in message.inner_text()
    screenshot(page, "athlete-p-get-error")

    page.get_by_label(label).fill("180")
    page.get_by_role("button", name="Save profile").click()
    row = page.locator("tr", has_text="(P_GET)").filter(has_text="180 W")
    row.wait_for()
    assert "entered by hand" in row.inner_text()
    protocols = _section(page, "Test protocols")
    protocols.get_by_label("Recovery power").select_option("midway")
    protocols.get_by_label("Recovery time").select_option("6")
    screenshot(page, "athlete-protocols")
    # ERG and MRC cannot hold the all-out: the interval test comes as FIT and ZWO only
    links = protocols.locator('[data-protocol="interval"] a')
    assert links.all_inner_texts() == ["FIT workout", "ZWO (Zwift)"]
    with page.expect_download() as download:
        links.get_by_text("ZWO (Zwift)").click()
    assert download.value.suggested_filename == "Rider without P_GET_interval-midway-6min.zwo"
    workout = ET.parse(download.value.path()).getroot().find("workout")
    # midway between P_GET 180 W and CP 250 W is 215 W (0.86 of FTP = CP), for 6 min
    rest = workout[2]
    assert (rest.get("Duration"), rest.get("Power")) == ("360", "0.8600")


def _solve(site: Site, course_id: int) -> dict:
    bearer = {"Authorization": f"Bearer {site.token}"}
    queued = httpx.post(
        f"{site.base_url}/api/v1/solves",
        json={"athlete_id": site.athlete_id, "course_id": course_id},
        headers=bearer,
    )
    assert queued.status_code == 202, queued.text
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        solve = httpx.get(f"{site.base_url}/api/v1/solves/{queued.json()['id']}", headers=bearer)
        if solve.json()["status"] in ("done", "failed"):
            return solve.json()
        time.sleep(0.5)
    raise AssertionError("the solve did not finish in 120 s")


def test_the_route_downloads_need_a_course_with_positions(coach_page, site: Site, tmp_path):
    page = coach_page
    bearer = {"Authorization": f"Bearer {site.token}"}
    # the demo course came from distances and elevations: no GPX or FIT course link
    page.goto(f"/solves/{site.solve_id}")
    page.locator(".downloads a").first.wait_for(timeout=60_000)
    downloads = page.locator(".downloads")
    assert downloads.get_by_role("link", name="GPX").count() == 0
    assert downloads.get_by_role("link", name="FIT course").count() == 0
    assert downloads.locator(".download-unavailable").all_inner_texts() == [
        "FIT course (unavailable)",
        "GPX (unavailable)",
    ]
    assert "this course has no positions" in downloads.inner_text()
    # which the API agrees with
    gpx = httpx.get(
        f"{site.base_url}/api/v1/solves/{site.solve_id}/plan?format=gpx", headers=bearer
    )
    assert gpx.status_code == 422 and "no positions" in gpx.json()["detail"]

    # a course with positions: both are links, and the GPX is the route
    path = write_course(tmp_path / "winding.geojson")
    course = httpx.post(
        f"{site.base_url}/api/v1/courses",
        files={"file": ("winding.geojson", path.read_bytes(), "application/geo+json")},
        data={"name": "Winding 5 km"},
        headers=bearer,
    )
    assert course.status_code == 201, course.text
    solve = _solve(site, course.json()["id"])
    assert solve["status"] == "done", solve["error"]
    page.goto(f"/solves/{solve['id']}")
    page.locator(".downloads a").first.wait_for(timeout=60_000)
    assert page.locator(".download-unavailable").count() == 0
    with page.expect_download() as download:
        page.locator(".downloads").get_by_role("link", name="GPX").click()
    gpx_root = ET.parse(download.value.path()).getroot()
    points = gpx_root.findall(".//{*}trkpt")
    # the winding course starts at 45° N 5° E (tests/support/course_rides.py)
    assert len(points) > 100
    assert abs(float(points[0].get("lat")) - 45.0) < 1e-4
    assert abs(float(points[0].get("lon")) - 5.0) < 1e-4
