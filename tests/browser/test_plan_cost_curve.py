"""The solve page draws the segmented plan's cost curve (fixtures in conftest.py)."""

from __future__ import annotations

import httpx
import pytest

from support.browser import Site, screenshot


def test_the_solve_page_draws_what_fewer_segments_cost(coach_page, site: Site):
    # The chart's points are the API's `cost_curve` of the plan's JSON, and the marked point
    # is the plan the downloads give, with its own cost.
    page = coach_page
    page.goto(f"/solves/{site.solve_id}")
    page.locator(".chart-cost-curve .main-svg").first.wait_for(timeout=60_000)
    plan = httpx.get(
        f"{site.base_url}/api/v1/solves/{site.solve_id}/plan?format=segments-json",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    traces = page.evaluate(
        "Array.from(document.querySelector('.chart-cost-curve').data, t => [t.name, t.x, t.y])"
    )
    curve, marked = traces
    assert curve[0] == "Seconds lost"
    assert curve[1] == [point["segments"] for point in plan["cost_curve"]]
    assert curve[2] == pytest.approx([point["seconds_lost"] for point in plan["cost_curve"]])
    assert marked[1] == [len(plan["segments"])]
    assert marked[2] == pytest.approx([plan["cost"]["cost_s"]])
    caption = page.locator(".cost-curve-caption").inner_text()
    assert caption.startswith(f"The automatic plan: {len(plan['segments'])} segments, ")
    screenshot(page, "solve-cost-curve")
