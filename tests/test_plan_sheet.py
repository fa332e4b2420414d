"""The printable sheet of a plan: one A4 page of HTML, parsed back with `html.parser`; the
table's numbers must be the segments' to the sheet's rounding."""

from __future__ import annotations

import re
from html.parser import HTMLParser

import pytest

from pacinglab.physics.parameters import Physiology
from pacinglab.plans import segment_solution
from pacinglab.plans.sheet import sheet_html

from conftest import TABLE_II
from plan_courses import PLAN_RIDER, plan_course, plan_problem

SUB_14 = Physiology(**TABLE_II[14])
MM_TO_PT = 72.0 / 25.4


class SheetReader(HTMLParser):
    """The tags, the table's cells row by row, the style and the header text of a sheet."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.rows: list[list[str]] = []
        self.style = ""
        self.header = ""
        self._where: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        self._where.append(tag)
        if tag == "tr":
            self.rows.append([])
        if tag in ("td", "th"):
            self.rows[-1].append("")

    def handle_endtag(self, tag):
        while self._where and self._where.pop() != tag:
            pass

    def handle_data(self, data):
        if "style" in self._where:
            self.style += data
        elif "td" in self._where or "th" in self._where:
            self.rows[-1][-1] += data
        elif "header" in self._where:
            self.header += data


@pytest.fixture(scope="module")
def plan_and_course():
    from pacinglab.solver.solve import solve

    course = plan_course("hilly", 8000.0)
    solution = solve(course, PLAN_RIDER, SUB_14)
    plan = segment_solution(solution, plan_problem(course, SUB_14), name="hilly")
    return plan, course


def read(plan, course) -> SheetReader:
    reader = SheetReader()
    reader.feed(sheet_html(plan, course))
    return reader


def clock_s(text: str) -> int:
    hours, minutes, seconds = (int(part) for part in text.split(":"))
    return 3600 * hours + 60 * minutes + seconds


def test_the_table_gives_each_segments_km_watts_range_time_and_cue(plan_and_course):
    plan, course = plan_and_course
    sheet = read(plan, course)
    head, *rows = sheet.rows
    assert head == ["#", "km", "W", "range W", "at end", "cue"]
    assert len(rows) == len(plan.segments)
    for index, (row, segment) in enumerate(zip(rows, plan.segments, strict=True)):
        number, km, watts, spread, at_end, cue = row
        assert int(number) == index + 1
        start_km, end_km = (float(part) for part in km.split("–"))
        assert start_km == pytest.approx(segment.start_m / 1000, abs=0.05)  # one decimal
        assert end_km == pytest.approx(segment.end_m / 1000, abs=0.05)
        assert float(watts) == pytest.approx(segment.power_w, abs=0.5)  # whole watts
        low, high = (float(part) for part in spread.split("–"))
        assert low == pytest.approx(segment.power_low_w, abs=0.5)
        assert high == pytest.approx(segment.power_high_w, abs=0.5)
        assert clock_s(at_end) == pytest.approx(segment.end_time_s, abs=0.5)
        assert cue == segment.cue
    assert "CP 242 W" in sheet.header


def test_it_prints_on_one_a4_page_with_no_script_and_nothing_fetched(plan_and_course):
    plan, course = plan_and_course
    sheet = read(plan, course)
    assert re.search(r"@page\s*{\s*size:\s*A4", sheet.style)
    names = [tag for tag, _ in sheet.tags]
    assert "script" not in names and "link" not in names and "img" not in names
    for _, attrs in sheet.tags:
        for name, value in attrs.items():
            if name != "xmlns":
                assert "://" not in (value or ""), (name, value)
    # the table's type: its rows (and the head) of 1.3 em and a 0.3 mm rule fit the 198 mm
    # the page leaves them (277 mm less the title's 18, the profile's 55 and 6 between)
    font_pt = float(re.search(r"table\s*{[^}]*font-size:\s*([\d.]+)pt", sheet.style).group(1))
    lines = len(plan.segments) + 1
    assert lines * (1.3 * font_pt + 0.3 * MM_TO_PT) <= (277 - 18 - 55 - 6) * MM_TO_PT
    assert font_pt >= 14.0  # 13 segments: large type (the 60-segment plan gets about 6 pt)


def test_the_profile_shades_every_other_segment_and_numbers_them(plan_and_course):
    plan, course = plan_and_course
    sheet = read(plan, course)
    svg = [attrs for tag, attrs in sheet.tags if tag == "svg"]
    assert len(svg) == 1 and svg[0]["viewbox"] == "0 0 1000 280"
    shaded = [attrs for tag, attrs in sheet.tags if tag == "rect"]
    assert len(shaded) == (len(plan.segments) + 1) // 2
    # the bands tile the plot's 942 drawing units in proportion to the segments' lengths
    first = plan.segments[0]
    width = float(shaded[0]["width"])
    assert width == pytest.approx(942.0 * first.length_m / 8000.0, abs=0.1)
