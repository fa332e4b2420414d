"""Solve again from a solve's page after the athlete's CP changed: the rerun's page shows both
finish times, their difference and the CP change (fixtures in conftest.py)."""

from __future__ import annotations

import re
import time

import httpx

from support.browser import Site, screenshot

PROFILE = {"cp_w": 242.0, "awc_j": 7841.0, "recovery_a": 0.0772, "recovery_b_w": 222.5}
RAISED_CP_W = 262.0


def _done(site: Site, headers: dict, solve_id: int) -> dict:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        solve = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers).json()
        if solve["status"] in ("done", "failed"):
            return solve
        time.sleep(0.5)
    raise AssertionError(f"solve {solve_id} did not finish in 120 s")


def _clock(seconds: float) -> str:
    """The page's `duration`: m:ss of the rounded seconds."""
    total = round(seconds)
    return f"{total // 60}:{total % 60:02d}"


def test_solve_again_after_a_cp_change_shows_both_times(coach_page, site: Site):
    page = coach_page
    headers = {"Authorization": f"Bearer {site.token}"}
    athlete = httpx.post(
        f"{site.base_url}/api/v1/athletes",
        json={"name": "Rerun rider", "profile": PROFILE},
        headers=headers,
    ).json()
    queued = httpx.post(
        f"{site.base_url}/api/v1/solves",
        json={"athlete_id": athlete["id"], "course_id": site.course_id},
        headers=headers,
    )
    assert queued.status_code == 202, queued.text
    original = _done(site, headers, queued.json()["id"])
    assert original["status"] == "done", original["error"]
    changed = httpx.patch(
        f"{site.base_url}/api/v1/athletes/{athlete['id']}",
        json={"cp_w": RAISED_CP_W},
        headers=headers,
    )
    assert changed.status_code == 200, changed.text

    page.goto(f"/solves/{original['id']}")
    page.get_by_role("button", name="Solve again").click()
    page.wait_for_url(re.compile(rf".*/solves/(?!{original['id']}$)\d+$"))
    rerun_id = int(page.url.rsplit("/", 1)[1])
    rerun = _done(site, headers, rerun_id)
    assert rerun["rerun_of_solve_id"] == original["id"]
    changes = page.locator(".rerun-changes")
    changes.get_by_role("table").first.wait_for()
    text = changes.inner_text()
    assert _clock(original["total_time_s"]) in text and _clock(rerun["total_time_s"]) in text
    difference = rerun["total_time_s"] - original["total_time_s"]
    assert difference < 0  # a higher CP is never slower
    assert page.locator(".rerun-difference").text_content() == f"{difference:.1f} s"
    row = changes.locator("tr", has_text="cp_w")
    assert row.locator("td").all_text_contents() == ["cp_w", "242", "262"]
    screenshot(page, "solve-rerun")
