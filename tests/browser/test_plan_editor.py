"""The coach edits the plan on the solve page: merges two segments, splits one, sets a
target, sees each change ridden before saving, saves it (the downloads then give it) and goes
back to the automatic plan (fixtures in conftest.py)."""

from __future__ import annotations

import time

import httpx
import pytest

from support.browser import Site, screenshot


def _api(site: Site, path: str, **kwargs):
    headers = {"Authorization": f"Bearer {site.token}"} | kwargs.pop("headers", {})
    return httpx.request(
        kwargs.pop("method", "GET"), f"{site.base_url}/api/v1{path}", headers=headers, **kwargs
    )


def _done(site: Site) -> dict:
    """The site's solve once done (it is queued as the site starts)."""
    deadline = time.monotonic() + 120.0
    while (document := _api(site, f"/solves/{site.solve_id}").json())["status"] != "done":
        assert time.monotonic() < deadline, document["status"]
        time.sleep(0.5)
    return document


def _ride_shown(page) -> str:
    ride = page.locator(".plan-edit-ride")
    ride.wait_for(timeout=60_000)
    return ride.inner_text()


def test_a_coach_edits_previews_saves_and_undoes_the_plan(coach_page, site: Site):
    solve = f"/solves/{site.solve_id}"
    _done(site)
    automatic = _api(site, f"{solve}/plan?format=segments-json").json()
    assert _api(site, solve).json()["plan"]["plan"] == "default"
    page = coach_page
    page.goto(solve)
    editor = page.locator(".plan-editor")
    editor.wait_for(timeout=60_000)
    rows = editor.locator("tbody tr")
    rows.nth(len(automatic["segments"]) - 1).wait_for(timeout=60_000)
    assert rows.count() == len(automatic["segments"])
    assert editor.locator(".plan-edit-status").inner_text() == "This is the automatic plan."
    # the automatic plan as it stands, ridden: the finish its cost gives
    shown = _ride_shown(page)
    first = automatic["segments"]
    preview = _api(
        site,
        f"{solve}/plan/preview",
        method="POST",
        json={"segments": [{"start_m": s["start_m"], "end_m": s["end_m"],
                            "power_w": s["power_w"]} for s in first]},
    ).json()  # fmt: skip
    assert f"{preview['min_w_j'] / 1000:.1f} kJ" in shown
    assert editor.get_by_role("button", name="Save this plan").is_disabled()

    # merge the 2nd and 3rd segments: one row fewer, ridden again
    rows.nth(1).get_by_role("button", name="Merge with next").click()
    assert rows.count() == len(first) - 1
    page.wait_for_function(
        "n => document.querySelector('.plan-edit-ride') && "
        "document.querySelector('.plan-edit-ride').innerText.includes('Segments\\n' + n)",
        arg=str(len(first) - 1),
        timeout=60_000,
    )
    # split the last segment at a km inside it, and give its second half 15 W less
    last = rows.nth(rows.count() - 1)
    at_km = (first[-1]["start_m"] + first[-1]["end_m"]) / 2000
    last.get_by_label("Where to split segment").fill(f"{at_km:.1f}")
    last.get_by_role("button", name="Split at km").click()
    assert rows.count() == len(first)
    target = rows.nth(rows.count() - 1).get_by_label("target power in watts")
    new_target = round(first[-1]["power_w"]) - 15
    target.fill(str(new_target))
    target.press("Tab")
    page.wait_for_function(
        "() => document.querySelector('.plan-edit-outcome').ariaBusy === 'false'", timeout=60_000
    )
    shown = _ride_shown(page)
    assert "Finish riding this plan" in shown
    # a split outside the segment is refused in words, the plan kept
    rows.nth(0).get_by_label("Where to split segment").fill("999")
    rows.nth(0).get_by_role("button", name="Split at km").click()
    said = editor.locator(".plan-edit-problem").inner_text()
    assert said.startswith("Split segment 1 at a km between 0.0 and ") and '"999"' in said
    assert rows.count() == len(first)
    assert _ride_shown(page) == shown  # the edit's ride still shown beside the refusal
    screenshot(page, "solve-plan-editor")
    screenshot(page, "solve-plan-editor", part=".plan-editor")

    try:
        editor.get_by_role("button", name="Save this plan").click()
        editor.locator(".success-text").wait_for(timeout=60_000)
        state = _api(site, solve).json()["plan"]
        assert state["plan"] == "edited" and state["saved_by"] == site.coach_email
        assert (
            editor.locator(".plan-edit-status")
            .inner_text()
            .startswith(f"This plan was edited by {site.coach_email}")
        )
        served = _api(site, f"{solve}/plan?format=segments-json")
        assert served.headers["PacingLab-Plan"] == "edited"
        targets = [s["power_w"] for s in served.json()["segments"]]
        assert len(targets) == len(first) and targets[-1] == pytest.approx(new_target)
        screenshot(page, "solve-plan-edited")
        editor.get_by_role("button", name="Back to the automatic plan").click()
        page.wait_for_function(
            "() => document.querySelector('.plan-edit-status').innerText"
            " === 'This is the automatic plan.'",
            timeout=60_000,
        )
        assert _api(site, solve).json()["plan"]["plan"] == "default"
        assert rows.count() == len(first)
    finally:
        _api(site, f"{solve}/plan", method="DELETE", headers={"If-Match": "*"})


def test_a_save_over_someone_elses_edit_is_refused_in_words(coach_page, site: Site):
    solve = f"/solves/{site.solve_id}"
    _done(site)
    page = coach_page
    page.goto(solve)
    editor = page.locator(".plan-editor")
    editor.locator(".plan-edit-ride").wait_for(timeout=60_000)
    end_m = _api(site, solve).json()["result"]["distance_m"][-1]
    try:
        # another coach's save after this page was loaded
        other = _api(
            site,
            f"{solve}/plan",
            method="PUT",
            json={"segments": [{"start_m": 0.0, "end_m": end_m, "power_w": 200.0}]},
            headers={"If-Match": "*"},
        )
        assert other.status_code == 200, other.text
        rows = editor.locator("tbody tr")
        target = rows.nth(rows.count() - 1).get_by_label("target power in watts")
        target.fill(str(int(target.input_value()) - 10))
        target.press("Tab")
        page.wait_for_function(
            "() => document.querySelector('.plan-edit-outcome').ariaBusy === 'false'",
            timeout=60_000,
        )
        editor.get_by_role("button", name="Save this plan").click()
        alert = editor.locator(".plan-edit-outcome [role=alert]")
        alert.wait_for(timeout=60_000)
        assert "has changed since you read it" in alert.inner_text()
        assert "reload the page" in alert.inner_text()
        served = _api(site, f"{solve}/plan?format=segments-json").json()
        assert [s["power_w"] for s in served["segments"]] == [200.0]  # theirs kept
    finally:
        _api(site, f"{solve}/plan", method="DELETE", headers={"If-Match": "*"})
