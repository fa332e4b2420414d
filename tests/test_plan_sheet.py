"""The race card of a plan, parsed back with `html.parser`: the table's numbers must be the
segments' to the card's rounding, its heading the names, date and band it was given. Chromium
prints it in tests/browser/test_race_card.py."""

from __future__ import annotations

import dataclasses
import re
from datetime import date
from html.parser import HTMLParser

import pytest

from pacinglab.physics.parameters import Physiology
from pacinglab.plans import segment_solution
from pacinglab.plans.sheet import (
    CardHeading,
    card_rows_room_mm,
    sheet_html,
    short_cue,
    target_size_pt,
)

from support.plan_courses import PLAN_RIDER, plan_course, plan_problem
from support.subjects import TABLE_II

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


def read(plan, course, heading=None, today=None) -> SheetReader:
    reader = SheetReader()
    reader.feed(sheet_html(plan, course, heading, today=today))
    return reader


def clock_s(text: str) -> int:
    hours, minutes, seconds = (int(part) for part in text.split(":"))
    return 3600 * hours + 60 * minutes + seconds


SHORT = {
    "start": "start hard",
    "descent": "descend, tuck",
    "push": "push",
    "steady": "steady",
    "recover": "ease",
    "coast": "freewheel, tuck",
}


def test_the_table_gives_each_segments_km_watts_range_time_and_cue(plan_and_course):
    plan, course = plan_and_course
    sheet = read(plan, course)
    head, *rows = sheet.rows
    assert head == ["#", "to km", "W", "range W", "at", "cue"]
    assert len(rows) == len(plan.segments)
    for index, (row, segment) in enumerate(zip(rows, plan.segments, strict=True)):
        number, km, watts, spread, at_end, cue = row
        assert int(number) == index + 1
        assert float(km) == pytest.approx(segment.end_m / 1000, abs=0.05)  # one decimal
        assert float(watts) == pytest.approx(segment.power_w, abs=0.5)  # whole watts
        low, high = (float(part) for part in spread.split("–"))
        assert low == pytest.approx(segment.power_low_w, abs=0.5)
        assert high == pytest.approx(segment.power_high_w, abs=0.5)
        assert clock_s(at_end) == pytest.approx(segment.end_time_s, abs=0.5)
        if segment.kind == "climb":
            ends_on_top = "to the top" in segment.cue
            words = "climb to the top" if ends_on_top else "climb on"
        else:
            words = SHORT[segment.kind]
        if segment.freewheel_m and segment.kind != "coast":
            starts = [f"{a / 1000:.1f}" for a, _ in segment.freewheel_m]
            words += "; freewheel km " + ", ".join(starts[:3]) + (", …" if starts[3:] else "")
        assert cue == words
    assert "CP 242 W" in sheet.header
    assert "hilly 8 km" in sheet.header  # the course's name, with no heading given


def test_a_cue_names_where_the_rider_freewheels_inside_the_segment(plan_and_course):
    plan, _ = plan_and_course
    steady = dataclasses.replace(
        plan.segments[0], kind="steady", freewheel_m=((7400.0, 7600.0), (8120.0, 8300.0))
    )
    assert short_cue(steady) == "steady; freewheel km 7.4, 8.1"
    five = dataclasses.replace(
        steady, freewheel_m=tuple((k * 100.0, k * 100.0 + 50) for k in range(5))
    )
    assert short_cue(five) == "steady; freewheel km 0.0, 0.1, 0.2, …"  # three, then more


def test_the_heading_names_the_athlete_the_course_the_date_and_the_band(plan_and_course):
    plan, course = plan_and_course
    heading = CardHeading("Ana <Ruiz>", "Col & Côte", date(2027, 6, 6), (1500.4, 1620.6))
    sheet = read(plan, course, heading)
    assert "Ana <Ruiz> · Col & Côte" in sheet.header  # escaped in the file, read back whole
    assert "Sunday 6 June 2027" in sheet.header
    assert "(band 0:25:00–0:27:01, ±1σ)" in sheet.header  # 1500.4 s and 1620.6 s, rounded
    undated = read(plan, course, CardHeading("Ana", "Col"), today=date(2027, 1, 2))
    assert "printed 2 January 2027 (no race date given)" in undated.header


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
    # 13 segments: the targets' largest type, 26 pt (rows of 1.25 em fit with room to spare)
    target_pt = float(re.search(r"td:nth-child\(3\)\s*{\s*font-size:\s*([\d.]+)pt", sheet.style)[1])
    assert target_pt == 26.0


def test_the_targets_type_fills_two_pages_and_is_never_below_16_pt():
    # two pages of 277 mm, less the heading (34 mm), the profile (36 mm) and the table's head
    # on each (11 pt × 1.25 + 0.3 mm = 5.15 mm), 90 % of it: 0.9 × 473.7 mm = 426.3 mm
    assert card_rows_room_mm() == pytest.approx(0.9 * (2 * 277 - 34 - 36 - 2 * 5.151), abs=0.01)
    # 25 rows: 17.05 mm each, (17.05 - 0.3) × 72 / 25.4 / 1.25 = 38 pt, above the largest, 26
    assert target_size_pt(25) == 26.0
    # 40 rows: 10.66 mm, 23.49 pt, rounded down to half a point
    assert target_size_pt(40) == 23.0
    # 60 rows and more: 16 pt, the least (60 rows need 441 mm of the 474 two pages hold)
    assert target_size_pt(60) == target_size_pt(100) == 16.0


def test_the_profile_shades_every_other_segment_and_numbers_them(plan_and_course):
    plan, course = plan_and_course
    sheet = read(plan, course)
    svg = [attrs for tag, attrs in sheet.tags if tag == "svg"]
    assert len(svg) == 1 and svg[0]["viewbox"] == "0 0 1000 190"
    shaded = [attrs for tag, attrs in sheet.tags if tag == "rect"]
    assert len(shaded) == (len(plan.segments) + 1) // 2
    # the bands tile the plot's 942 drawing units in proportion to the segments' lengths
    first = plan.segments[0]
    width = float(shaded[0]["width"])
    assert width == pytest.approx(942.0 * first.length_m / 8000.0, abs=0.1)
