"""A solve of a course with a hairpin: the solve page says what the corner speed limits cost at
the finish, with and without them, and draws the cap of each step as a thin grey line on the
speed panel, in the legend (fixtures in conftest.py)."""

from __future__ import annotations

import time
from pathlib import Path

import httpx
import numpy as np

from support.browser import Site, screenshot, wait_until_drawn
from support.descents import hairpin_descent
from support.writers import write_geojson

CAP = "Corner speed limit"


def _done(site: Site, headers: dict, solve_id: int) -> dict:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        solve = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers).json()
        if solve["status"] in ("done", "failed"):
            return solve
        time.sleep(0.5)
    raise AssertionError(f"solve {solve_id} did not finish in 120 s")


def _clock(seconds: float) -> str:
    """The dashboard's m:ss (h:mm:ss from an hour), rounded to the second."""
    total = round(seconds)
    hours, minutes, secs = total // 3600, total % 3600 // 60, total % 60
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


def test_the_corners_cost_is_said_and_the_cap_drawn_on_the_speed_panel(
    coach_page, site: Site, tmp_path: Path
):
    page = coach_page
    headers = {"Authorization": f"Bearer {site.token}"}
    hairpin = hairpin_descent()  # 3 km down at 6 % with a 180° bend of 15 m radius
    positions = np.column_stack((hairpin.longitude_deg, hairpin.latitude_deg, hairpin.elevation_m))
    geojson = write_geojson(tmp_path / "hairpin.geojson", [positions.tolist()])
    course = httpx.post(
        f"{site.base_url}/api/v1/courses",
        files={"file": ("hairpin.geojson", geojson.read_bytes())},
        data={"name": "Hairpin descent"},
        headers=headers,
    )
    assert course.status_code == 201, course.text
    queued = httpx.post(
        f"{site.base_url}/api/v1/solves",
        json={"athlete_id": site.athlete_id, "course_id": course.json()["id"], "options": {}},
        headers=headers,
    )
    assert queued.status_code == 202, queued.text
    solve = _done(site, headers, queued.json()["id"])
    assert solve["status"] == "done", solve["error"]
    limits = solve["result"]["speed_limits"]
    assert limits["binding"]  # the hairpin binds: the plan brakes for it

    page.goto(f"/solves/{solve['id']}")
    wait_until_drawn(page)
    chart = page.locator(".chart-stack")
    chart.locator(".legendtext", has_text=CAP).wait_for()
    text = page.locator(".speed-limits-summary").inner_text()
    cost = limits["time_s"] - limits["time_without_s"]
    assert (
        f"The corners cost {_clock(cost)}: {_clock(limits['time_s'])} with them, "
        f"{_clock(limits['time_without_s'])} without."
    ) in text
    traces = chart.evaluate(
        "element => element.data.map((t) => ({name: t.name, yaxis: t.yaxis, x: t.x, y: t.y, "
        "color: t.line && t.line.color, width: t.line && t.line.width}))"
    )
    cap = next(trace for trace in traces if trace["name"] == CAP)
    # the API's caps in km/h, one per step (repeated at the finish), gaps where there is none
    expected = [None if c is None else c * 3.6 for c in limits["cap_mps"]]
    assert cap["yaxis"] == "y3" and cap["width"] == 1
    assert cap["y"][:-1] == expected and cap["y"][-1] == expected[-1]
    assert cap["x"] == [d / 1000 for d in solve["result"]["distance_m"]]
    assert None in cap["y"]  # after the hairpin the straight has no cap
    # the speed panel's top leaves room above the fastest speed, not the caps far from the bend
    top = chart.evaluate("element => element.layout.yaxis3.range[1]")
    speeds = [v * 3.6 for v in solve["result"]["speed_mps"]]
    assert max(speeds) < top < max(c for c in cap["y"] if c is not None)
    screenshot(page, "solve-corners")
