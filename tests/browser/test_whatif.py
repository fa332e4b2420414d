"""What-ifs from a solve's page: a bad change is shown next to the field, a good list is solved
row by row and drawn as the API's table (fixtures in conftest.py)."""

from __future__ import annotations

import time

import httpx

from support.browser import PHONE, Site, screenshot, wait_until_drawn

WAIT_S = 120.0


def _done(site: Site, headers: dict, path: str) -> dict:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        document = httpx.get(f"{site.base_url}/api/v1{path}", headers=headers).json()
        if document["status"] in ("done", "failed", "cancelled"):
            return document
        time.sleep(0.5)
    raise AssertionError(f"{path} did not finish in {WAIT_S:.0f} s")


def _clock(seconds: float) -> str:
    """The page's `duration`: m:ss of the rounded seconds."""
    total = round(seconds)
    return f"{total // 60}:{total % 60:02d}"


def test_a_whatif_table_from_the_solve_page(coach_page, site: Site):
    page = coach_page
    headers = {"Authorization": f"Bearer {site.token}"}
    solve = _done(site, headers, f"/solves/{site.solve_id}")  # the demo solve
    assert solve["status"] == "done", solve["error"]
    page.goto(f"/solves/{solve['id']}")
    wait_until_drawn(page)
    section = page.locator(".whatifs")
    changes = section.get_by_label("Changes (optional)")

    changes.fill("cda_m2=-2%, drag=-2%")
    section.get_by_role("button", name="Run the what-ifs").click()
    message = section.locator(".form-group-error .error-message")
    message.wait_for()
    assert "unknown key 'drag'" in message.text_content()
    assert "cda_m2" in page.locator(".error-summary").inner_text()

    changes.fill("cda_m2=-2%, headwind_mps=+1")
    with page.expect_response(
        lambda answer: (
            answer.url.endswith("/api/v1/solves/whatif") and answer.request.method == "POST"
        )
    ) as posted:
        section.get_by_role("button", name="Run the what-ifs").click()
    run = posted.value.json()
    assert run["vary"] == ["cda_m2=-2%", "headwind_mps=+1"]
    assert run["options"] == solve["options"]  # the solve's own options
    result = _done(site, headers, f"/solves/whatif/{run['id']}")["result"]
    rows = section.locator(".whatif-result tbody tr")
    rows.nth(1).wait_for()
    cells = [row.locator("td").all_text_contents() for row in rows.all()]
    assert len(cells) == 2
    for shown, row in zip(cells, result["rows"], strict=True):
        sign = "−" if row["delta_s"] < 0 else "+"
        delta = f"{sign}{abs(row['delta_s']):.1f} s"
        assert shown[1] == row["change"]
        assert shown[3:] == [_clock(row["total_time_s"]), delta]
    # each key in words with its unit (frontend/js/profile.js), the key under it to type
    assert [cell[0] for cell in cells] == ["Drag area (CdA)cda_m2", "Headwindheadwind_mps"]
    # the demo athlete's CdA 0.32 m² less 2 %, and 0 + 1 m/s of headwind
    assert [cell[2] for cell in cells] == ["0.3136 m²", "1 m/s"]
    # less drag is faster, a headwind slower
    assert cells[0][4].startswith("−") and cells[1][4].startswith("+")
    assert section.locator(".whatif-base").text_content() == _clock(result["base_time_s"])
    assert section.locator(".whatif-worth li").count() == 2
    screenshot(page, "solve-whatif")
    # no column hides past the table's box on a phone
    page.set_viewport_size(PHONE)
    hidden = section.locator(".whatif-table").evaluate(
        "(el) => el.scrollWidth - el.parentElement.clientWidth"
    )
    assert hidden <= 0, f"the what-if table runs {hidden} px past its box at 375 px"
