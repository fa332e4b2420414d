"""A solve into the wind: the solve page draws the feels-like elevation as a dashed line beside
the elevation, in the legend, and says how much the climbing feels like (fixtures in
conftest.py)."""

from __future__ import annotations

import time
from pathlib import Path

import httpx

from support.browser import Site, screenshot, wait_until_drawn
from support.course_rides import write_course

WIND = {"wind_speed_mps": 6.0, "wind_from_deg": 90.0}
"""From the east, into the face of a rider on the winding course (east, ±30°)."""
FEELS_LIKE = "Feels like, with the wind"


def _done(site: Site, headers: dict, solve_id: int) -> dict:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        solve = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers).json()
        if solve["status"] in ("done", "failed"):
            return solve
        time.sleep(0.5)
    raise AssertionError(f"solve {solve_id} did not finish in 120 s")


def test_the_feels_like_elevation_is_drawn_dashed_beside_the_elevation(
    coach_page, site: Site, tmp_path: Path
):
    page = coach_page
    headers = {"Authorization": f"Bearer {site.token}"}
    course = httpx.post(
        f"{site.base_url}/api/v1/courses",
        files={"file": ("winding.geojson", write_course(tmp_path / "w.geojson").read_bytes())},
        data={"name": "Winding 5 km"},
        headers=headers,
    )
    assert course.status_code == 201, course.text
    queued = httpx.post(
        f"{site.base_url}/api/v1/solves",
        json={"athlete_id": site.athlete_id, "course_id": course.json()["id"], "options": WIND},
        headers=headers,
    )
    assert queued.status_code == 202, queued.text
    solve = _done(site, headers, queued.json()["id"])
    assert solve["status"] == "done", solve["error"]
    wind = solve["result"]["wind"]

    page.goto(f"/solves/{solve['id']}")
    wait_until_drawn(page)
    chart = page.locator(".chart-stack")
    chart.locator(".legendtext", has_text=FEELS_LIKE).wait_for()
    assert chart.locator(".legendtext", has_text="Elevation").count() == 1
    traces = chart.evaluate(
        "element => element.data.map((t) => ({name: t.name, yaxis: t.yaxis, "
        "dash: t.line && t.line.dash, x: t.x, y: t.y}))"
    )
    felt = next(trace for trace in traces if trace["name"] == FEELS_LIKE)
    # its gentle bends cap the speed far above every speed ridden (more than 1.25 × the
    # fastest): no cap line is drawn, named in the legend or pointed to in the words
    caps = [cap for cap in solve["result"]["speed_limits"]["cap_mps"] if cap is not None]
    assert caps and min(caps) > 1.25 * max(solve["result"]["speed_mps"])
    assert "Corner speed limit" not in [trace["name"] for trace in traces]
    assert "grey line" not in page.locator(".speed-limits-summary").inner_text()
    # the API's numbers as they are, on the elevation panel, dashed
    assert (felt["yaxis"], felt["dash"]) == ("y", "dash")
    assert felt["y"] == wind["feels_like_elevation_m"]
    assert felt["x"] == [d / 1000 for d in wind["distance_m"]]
    summary = wind["summary"]
    assert summary["feels_like_climbing_m"] > summary["climbing_m"]  # into the wind: harder
    text = page.locator(".wind-summary").inner_text()
    assert (
        f"the {summary['climbing_m']:.0f} m of climbing feel like "
        f"{summary['feels_like_climbing_m']:,.0f} m"
    ) in text
    screenshot(page, "solve-wind")
