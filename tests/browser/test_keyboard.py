"""The dashboard with the keyboard alone: sign in and start a solve with Tab, typing and
Enter, every focused control showing its focus (fixtures in conftest.py)."""

from __future__ import annotations

import re

from support.browser import Site, screenshot, wait_until_drawn

MAX_TABS = 80
FOCUSED = """() => {
  const el = document.activeElement;
  const style = getComputedStyle(el);
  return {
    tag: el.tagName.toLowerCase(),
    text: (el.innerText || el.value || "").trim(),
    name: el.getAttribute("name"),
    outline: style.outlineStyle === "none" ? 0 : parseFloat(style.outlineWidth),
    shadow: style.boxShadow,
  };
}"""


def focused(page) -> dict:
    """What has the focus, and how wide its focus outline is (px)."""
    return page.evaluate(FOCUSED)


def tab_to(page, matches) -> dict:
    """Press Tab until `matches(focused)`; every control passed on the way shows its focus."""
    for _ in range(MAX_TABS):
        page.keyboard.press("Tab")
        now = focused(page)
        if now["tag"] == "body":
            continue  # past the footer's last link the focus leaves the page, then comes back
        assert now["outline"] >= 3 or now["shadow"] != "none", f"no visible focus on {now}"
        if matches(now):
            return now
    raise AssertionError(f"no control matched within {MAX_TABS} presses of Tab")


def test_signing_in_and_starting_a_solve_with_the_keyboard_only(page, site: Site):
    page.goto("/")
    page.get_by_role("heading", name="Sign in").wait_for()
    # the sign-in form opens with the focus in its first field
    assert focused(page)["name"] == "email"
    page.keyboard.type(site.coach_email)
    tab_to(page, lambda now: now["name"] == "password")
    page.keyboard.type(site.coach_password)
    page.keyboard.press("Enter")
    page.locator("nav#nav:not([hidden])").wait_for()
    wait_until_drawn(page)
    tab_to(page, lambda now: now["tag"] == "a" and now["text"] == "New solve")
    screenshot(page, "keyboard-focus")
    page.keyboard.press("Enter")
    page.get_by_role("heading", name="New solve").wait_for()
    page.get_by_role("button", name="Start the solve").wait_for()
    tab_to(page, lambda now: now["tag"] == "button" and now["text"] == "Start the solve")
    page.keyboard.press("Enter")
    page.wait_for_url(re.compile(r"/solves/\d+$"))
    page.locator("main h1", has_text=" on ").wait_for()
