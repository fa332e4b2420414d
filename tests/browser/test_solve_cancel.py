"""Cancelling a running solve from its page (fixtures in conftest.py)."""

from __future__ import annotations

import httpx

from support.browser import Site, screenshot

# A grid of about 60 × 70 × 70 nodes at 50 m steps: some 20 s on the demo course, so the solve
# is still queued or running when the page opens and its Cancel button is pressed.
SLOW_OPTIONS = {"step_m": 50, "v_nodes": 61, "w_nodes": 73, "u_nodes": 73}


def test_a_running_solve_is_cancelled_from_its_page(coach_page, site: Site):
    page = coach_page
    headers = {"Authorization": f"Bearer {site.token}"}
    queued = httpx.post(
        f"{site.base_url}/api/v1/solves",
        json={"athlete_id": site.athlete_id, "course_id": site.course_id, "options": SLOW_OPTIONS},
        headers=headers,
    )
    assert queued.status_code == 202, queued.text
    solve_id = queued.json()["id"]
    page.goto(f"/solves/{solve_id}")
    cancel = page.get_by_role("button", name="Cancel")
    cancel.wait_for()
    assert page.locator(".solve-progress .tag").text_content() in ("Queued", "Running")
    screenshot(page, "solve-running")
    cancel.click()
    page.locator(".tag-cancelled").wait_for()
    assert "cancelled before it finished" in page.locator("main").inner_text()
    assert page.get_by_role("button", name="Cancel").count() == 0
    solve = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers).json()
    assert (solve["status"], solve["result"]) == ("cancelled", None)
    screenshot(page, "solve-cancelled")
    # a finished solve is deleted from its page, with its plan
    page.once("dialog", lambda dialog: dialog.accept())
    page.get_by_role("button", name="Delete this solve").click()
    page.wait_for_url(f"**/athletes/{site.athlete_id}")
    gone = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers)
    assert gone.status_code == 404
