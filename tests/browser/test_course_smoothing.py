"""The course page's smoothing: the file's profile beside the cleaned one, and a new version
of the course with another smoothing (fixtures in conftest.py)."""

from __future__ import annotations

import httpx

from support.browser import Site, screenshot

SIX_POINTS = "distance_m,elevation_m\n0,100\n2400,160\n4800,220\n7200,280\n9600,200\n12000,120\n"


def test_a_new_version_with_no_smoothing_keeps_the_files_climbing(coach_page, site: Site, tmp_path):
    page = coach_page
    course = tmp_path / "six-points.csv"
    course.write_text(SIX_POINTS)
    page.goto("/courses")
    page.get_by_label("Course file").set_input_files(course)
    page.get_by_label("Name (optional)").fill("Six points")
    page.get_by_role("button", name="Upload course").click()
    page.get_by_role("heading", name="Six points").wait_for()
    page.locator(".chart-elevation .main-svg").first.wait_for()
    first_id = int(page.url.rsplit("/", 1)[1])
    # the cleaned profile (area, grade colours) and the file's 6 points, as a dotted line
    drawn = page.evaluate(
        "document.querySelector('.chart-elevation').data.map(t => [t.name, t.x.length])"
    )
    assert drawn[2] == ["File, before cleaning", 6]
    # 50 m smoothing rounds the summit by 50 × (2.5 % + 3.3 %) / √(2π) = 1.2 m: 179 m
    assert "179 m" in page.locator(".facts").inner_text()

    smoothing = page.get_by_label("Elevation smoothing (m)")
    smoothing.fill("-5")
    page.get_by_role("button", name="Make a new version").click()
    message = page.locator('[data-field="smoothing_m"] .error-message')
    message.wait_for()
    assert "outside 0–500 m" in message.inner_text()

    smoothing.fill("0")
    page.get_by_role("button", name="Make a new version").click()
    page.wait_for_url(lambda url: not url.endswith(f"/courses/{first_id}"))
    page.locator(".chart-elevation .main-svg").first.wait_for()
    assert "180 m" in page.locator(".facts").inner_text()  # the file's 60 + 60 + 60 m
    version_id = int(page.url.rsplit("/", 1)[1])
    version = httpx.get(
        f"{site.base_url}/api/v1/courses/{version_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    assert (version["version_of_id"], version["smoothing_m"]) == (first_id, 0.0)
    assert page.get_by_role("link", name=f"course {first_id}").count() == 1
    screenshot(page, "course-version")
