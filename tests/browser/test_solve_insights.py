"""Where watts matter most on the solve page: asked for on the new-solve form, drawn as a band of
one bar per kilometre under the elevation, coloured by the seconds a watt saves there, with a
key in words (fixtures in conftest.py)."""

from __future__ import annotations

import re
import time

import httpx
import pytest

from support.browser import Site, screenshot

FIGURE = """() => {
  const chart = document.querySelector(".chart-stack");
  const band = chart.data.find((trace) => trace.name === "Where watts matter most");
  return {
    saved: band.customdata,
    colours: band.marker.color,
    bars: chart.querySelectorAll(".subplot.xy6 .barlayer .point path").length,
    band: chart.layout.yaxis6.domain,
    elevation: chart.layout.yaxis.domain,
    power: chart.layout.yaxis2.domain,
  };
}"""


def _done(site: Site, solve_id: int) -> dict:
    headers = {"Authorization": f"Bearer {site.token}"}
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        solve = httpx.get(f"{site.base_url}/api/v1/solves/{solve_id}", headers=headers).json()
        if solve["status"] in ("done", "failed"):
            return solve
        time.sleep(0.5)
    raise AssertionError(f"solve {solve_id} did not finish in 180 s")


def test_the_band_under_the_elevation_says_where_a_watt_saves_the_most(coach_page, site: Site):
    page = coach_page
    page.goto("/solves/new")
    page.get_by_label("Athlete").select_option(label="Subject 14 (Table II)")
    page.get_by_label("Where watts matter most").select_option(
        label="Yes, show it under the elevation"
    )
    page.get_by_role("button", name="Start the solve").click()
    page.wait_for_url(re.compile(r"/solves/\d+$"))
    solve = _done(site, int(page.url.rsplit("/", 1)[1]))
    assert solve["status"] == "done", solve["error"]
    assert solve["options"]["insights"] is True
    insights = solve["result"]["insights"]

    key = page.locator(".insights-key")
    key.wait_for(timeout=60_000)
    page.locator(".chart-stack .main-svg").first.wait_for()
    figure = page.evaluate(FIGURE)
    # one bar per kilometre, each carrying the API's seconds per watt (the page computes none)
    assert figure["saved"] == pytest.approx(insights["s_per_w"], abs=1e-12)
    assert figure["colours"] == figure["saved"]
    assert figure["bars"] == len(insights["km_start_m"])
    # the band sits under the elevation and above the power panel, on the shared distance axis
    assert figure["elevation"][0] > figure["band"][1] > figure["band"][0] > figure["power"][1]
    most = max(insights["s_per_w"])
    where = insights["s_per_w"].index(most)
    from_km = insights["km_start_m"][where] / 1000
    to_km = (insights["km_start_m"] + [solve["result"]["distance_m"][-1]])[where + 1] / 1000
    text = key.inner_text()
    assert "holding 1 watt more over each kilometre" in text
    assert f"A watt is worth most from {from_km:.0f} to {to_km:.0f} km: {most:.2f} s." in text
    assert (
        f"1 kJ more W' (anaerobic capacity) at the start would save {insights['s_per_kj'][0]:.1f} s"
        in text
    )
    screenshot(page, "solve-insights")
