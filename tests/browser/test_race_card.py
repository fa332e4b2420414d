"""The race card and the top-tube strip in Chromium: each layout printed to PDF (the page
count read back from the PDF's page tree), the computed type of the targets, and, with
PACINGLAB_SCREENSHOTS=1, screenshots at 1440 and 375 px and as printed.

The plans are 40 km of rolling course cut into the default count of segments, 25 and 60
(the layout depends on the segments' number, not on how they were found), and into the most
a plan has, 100; and the demo solve's, as the server gives them."""

from __future__ import annotations

import itertools
import os
import re
import time
from datetime import date

import httpx
import pytest

from pacinglab.plans.segments import MAX_PLAN_SEGMENTS, Segment, SegmentPlan, default_segment_count
from pacinglab.plans.sheet import MIN_TARGET_PT, CardHeading, sheet_html, strip_html

from support.browser import DESKTOP, PHONE, SCREENSHOT_DIR
from support.plan_courses import plan_course

LENGTH_M = 40000.0
COURSE = plan_course("rolling", LENGTH_M)
HEADING = CardHeading(
    athlete="Zoë Brûlé",
    course="Nuits-St-Georges TT",
    race_date=date(2027, 5, 16),
    finish_band_s=(3750.0, 3830.0),
)
PX_PER_PT = 96.0 / 72.0
A4_WIDTH_PX = 794


def forty_km_plan(count: int) -> SegmentPlan:
    """`count` equal segments over 40 km at 38 km/h, targets 240–330 W, every kind of cue."""
    kinds = ("start", "climb", "descent", "push", "steady", "recover", "coast")
    edges = [LENGTH_M * i / count for i in range(count + 1)]
    speed = 38.0 / 3.6
    segments = []
    for i in range(count):
        watts = 240.0 + (i * 37) % 91
        kind = kinds[i % len(kinds)]
        segments.append(
            Segment(
                start_m=edges[i],
                end_m=edges[i + 1],
                power_w=watts,
                power_low_w=watts - 7,
                power_high_w=watts + 7,
                speed_mps=speed,
                end_time_s=edges[i + 1] / speed,
                cue=f"{kind} {watts:.0f} W to the top, km {edges[i + 1] / 1000:.1f}",
                kind=kind,
            )
        )
    return SegmentPlan(tuple(segments), 300.0, LENGTH_M / speed, name="rolling 40 km")


def pdf_pages(pdf: bytes) -> int:
    """The page count of a PDF: its page objects, which the page tree's /Count must equal."""
    pages = len(re.findall(rb"/Type\s*/Page(?![s\w])", pdf))
    counts = [int(n) for n in re.findall(rb"/Type\s*/Pages\b[^>]*?/Count\s+(\d+)", pdf)]
    counts += [int(n) for n in re.findall(rb"/Count\s+(\d+)[^>]*?/Type\s*/Pages\b", pdf)]
    assert counts and max(counts) == pages, (pages, counts)
    return pages


def shoot(page, name: str) -> None:
    """With PACINGLAB_SCREENSHOTS=1: at 1440 and 375 px, and as printed on A4."""
    if os.environ.get("PACINGLAB_SCREENSHOTS") != "1":
        return
    SCREENSHOT_DIR.mkdir(parents=True, exist_ok=True)
    for size in (DESKTOP, PHONE):
        page.set_viewport_size(size)
        page.screenshot(path=SCREENSHOT_DIR / f"{name}-{size['width']}.png", full_page=True)
    page.emulate_media(media="print")
    page.set_viewport_size({"width": A4_WIDTH_PX, "height": 1123})
    page.screenshot(path=SCREENSHOT_DIR / f"{name}-print.png", full_page=True)
    page.emulate_media(media="screen")


@pytest.fixture
def card_page(browser):
    context = browser.new_context(viewport=DESKTOP)
    context.route("**/*", lambda route: route.abort())  # the files fetch nothing
    page = context.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    yield page
    context.close()
    assert errors == []


COUNTS = sorted({default_segment_count(LENGTH_M), 25, 60})
"""Today's default on 40 km, 25, and 60 (the default before one segment per 1.6 km)."""


@pytest.mark.parametrize("count", COUNTS)
def test_a_40_km_card_prints_on_two_a4_pages_with_targets_of_16_pt(card_page, count):
    card_page.set_content(sheet_html(forty_km_plan(count), COURSE, HEADING))
    sizes = card_page.eval_on_selector_all(
        "table.targets tbody td:nth-child(3)",
        "cells => cells.map(c => parseFloat(getComputedStyle(c).fontSize))",
    )
    assert len(sizes) == count
    assert min(sizes) >= MIN_TARGET_PT * PX_PER_PT - 1e-3  # 16 pt = 21.33 px, to 4 decimals
    header = card_page.inner_text("header")
    assert "Zoë Brûlé · Nuits-St-Georges TT" in header
    assert "Sunday 16 May 2027" in header
    assert "band 1:02:30–1:03:50" in header
    assert pdf_pages(card_page.pdf(format="A4", prefer_css_page_size=True)) <= 2
    # the profile's numbers never overlap: each starts after the one before ends
    boxes = card_page.eval_on_selector_all(
        "svg.profile text[text-anchor=middle][font-size='14']",
        "ts => ts.map(t => { const b = t.getBBox(); return [b.x, b.x + b.width]; })",
    )
    assert boxes and all(b[0] > a[1] for a, b in itertools.pairwise(boxes))
    shoot(card_page, f"race-card-{count}")


def test_the_most_segments_a_plan_has_still_print_at_16_pt(card_page):
    card_page.set_content(sheet_html(forty_km_plan(MAX_PLAN_SEGMENTS), COURSE, HEADING))
    sizes = card_page.eval_on_selector_all(
        "table.targets tbody td:nth-child(3)",
        "cells => cells.map(c => parseFloat(getComputedStyle(c).fontSize))",
    )
    assert (
        len(sizes) == MAX_PLAN_SEGMENTS and min(sizes) >= MIN_TARGET_PT * PX_PER_PT - 1e-3
    )  # computed styles keep 4 decimals
    # 100 rows of 16 pt type need 3 pages (2 × 277 mm hold about 70)
    assert pdf_pages(card_page.pdf(format="A4", prefer_css_page_size=True)) == 3


@pytest.mark.parametrize("count", COUNTS)
def test_the_strip_gives_targets_and_km_on_one_page(card_page, count):
    plan = forty_km_plan(count)
    card_page.set_content(strip_html(plan, HEADING))
    cells = card_page.eval_on_selector_all(
        "table.targets tbody tr", "rows => rows.map(r => [...r.cells].map(c => c.innerText))"
    )
    assert cells == [[f"{s.end_m / 1000:.1f}", f"{s.power_w:.0f}"] for s in plan.segments]
    sizes = card_page.eval_on_selector_all(
        "table.targets tbody td:nth-child(2)",
        "cells => cells.map(c => parseFloat(getComputedStyle(c).fontSize))",
    )
    assert min(sizes) >= 30 * PX_PER_PT - 1e-3  # computed styles keep 4 decimals
    assert pdf_pages(card_page.pdf(format="A4", prefer_css_page_size=True)) == 1
    shoot(card_page, f"top-tube-strip-{count}")


def test_the_demo_solves_card_and_strip_from_the_server(card_page, site):
    """The card and the strip the server gives for the demo solve (20 km, the default count
    of segments, real cues and profile), as a coach downloads them."""
    bearer = {"Authorization": f"Bearer {site.token}"}
    url = f"{site.base_url}/api/v1/solves/{site.solve_id}"
    deadline = time.monotonic() + 120.0
    while httpx.get(url, headers=bearer).json()["status"] != "done":
        assert time.monotonic() < deadline, "the demo solve did not finish in 2 minutes"
        time.sleep(0.5)
    segments = httpx.get(f"{url}/plan?format=segments-json", headers=bearer).json()["segments"]
    for fmt, name in (("html", "race-card-demo"), ("strip", "top-tube-strip-demo")):
        answer = httpx.get(f"{url}/plan?format={fmt}", headers=bearer)
        assert answer.status_code == 200, answer.text
        card_page.set_content(answer.text)
        title = {"html": "Subject 14 (Table II) · Demo rolling 20 km: race card",
                 "strip": "Demo rolling 20 km: top-tube strip"}[fmt]  # fmt: skip
        assert card_page.title() == title
        column = 3 if fmt == "html" else 2
        targets = card_page.eval_on_selector_all(
            f"table.targets tbody td:nth-child({column})", "cells => cells.map(c => c.innerText)"
        )
        assert targets == [f"{s['power_w']:.0f}" for s in segments]
        assert pdf_pages(card_page.pdf(format="A4", prefer_css_page_size=True)) <= 2
        shoot(card_page, name)
