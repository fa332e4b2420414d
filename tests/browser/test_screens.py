"""Screens that no other browser test photographs: the course list and the new-solve form
(fixtures in conftest.py; PACINGLAB_SCREENSHOTS=1 writes them to docs/screenshots)."""

from __future__ import annotations

from support.browser import PHONE, Site, screenshot, wait_until_drawn


def test_the_course_list_and_the_new_solve_form_fit_a_phone(coach_page, site: Site):
    page = coach_page
    for path, name, heading in (
        ("/courses", "courses", "Courses"),
        ("/solves/new", "new-solve", "New solve"),
    ):
        page.goto(path)
        wait_until_drawn(page)
        page.get_by_role("heading", name=heading, level=1).wait_for()
        screenshot(page, name)
        if name == "new-solve":
            screenshot(page, name, part="main form")
        page.set_viewport_size(PHONE)
        # every form control fits inside the 375 px page: none runs off its right edge
        overflowing = page.evaluate(
            """() => [...document.querySelectorAll('main input, main select, main button')]
                 .filter((el) => el.getBoundingClientRect().right > window.innerWidth)
                 .map((el) => el.name || el.textContent)"""
        )
        assert overflowing == [], (path, overflowing)
        assert page.evaluate("document.documentElement.scrollWidth") <= PHONE["width"]
