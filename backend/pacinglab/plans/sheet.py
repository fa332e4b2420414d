"""A segmented plan as a printable sheet for the top tube: one A4 page of HTML.

The page holds the plan's name, the athlete's CP and the predicted time; the course's elevation
profile with the segments drawn over it (an inline SVG drawn here: every other segment shaded,
each numbered, kilometre ticks); and a table in the largest type that fits the page, one row
per segment: number, km from–to, target W, range W, time at its end (h:mm:ss from the start)
and the cue (in `CUE_EM` of the table's type: the numbers are what a glance takes in).

Print CSS: `@page { size: A4 portrait; margin: 10mm }`, so the page is 190 × 277 mm inside its
margins. The profile takes `PROFILE_HEIGHT_MM`, the title `TITLE_HEIGHT_MM`; the table's type
is the largest up to `MAX_FONT_PT` that fits both the page's height (rows of 1.3 × the type
and a `RULE_MM` rule, with `FIT_MARGIN` to spare) and
its width (the longest row at about 0.6 em per character, the cue's at `CUE_EM` of that, no
wrapping).

No scripts, no external resources: the file prints as it is, offline.
"""

from __future__ import annotations

import html

import numpy as np

from pacinglab.physics.course import Course
from pacinglab.plans.segments import Segment, SegmentPlan
from pacinglab.text import clock_text

PAGE_WIDTH_MM = 190.0
PAGE_HEIGHT_MM = 277.0
TITLE_HEIGHT_MM = 18.0
PROFILE_HEIGHT_MM = 55.0
TABLE_MARGIN_MM = 6.0
POINTS_PER_MM = 72.0 / 25.4
ROW_HEIGHT_EM = 1.3
CHARACTER_WIDTH_EM = 0.6
MAX_FONT_PT = 20.0
MIN_FONT_PT = 5.0
CUE_EM = 0.7
RULE_MM = 0.3
FIT_MARGIN = 0.95

SVG_WIDTH = 1000.0
SVG_HEIGHT = 280.0
"""The profile's drawing units; it is scaled to the page's width."""

SVG_MARGIN = 34.0
SHADE = "#d8e4f0"
GROUND = "#7a7a7a"

COLUMNS = ("#", "km", "W", "range W", "at end", "cue")


def row_cells(index: int, segment: Segment) -> tuple[str, ...]:
    """The table's cells of a segment, as the sheet prints them."""
    return (
        str(index + 1),
        f"{segment.start_m / 1000:.1f}–{segment.end_m / 1000:.1f}",
        f"{segment.power_w:.0f}",
        f"{segment.power_low_w:.0f}–{segment.power_high_w:.0f}",
        clock_text(segment.end_time_s),
        segment.cue,
    )


def font_size_pt(rows: list[tuple[str, ...]]) -> float:
    """The largest type (module docstring) at which the table fits the page."""
    height_mm = PAGE_HEIGHT_MM - TITLE_HEIGHT_MM - PROFILE_HEIGHT_MM - TABLE_MARGIN_MM
    lines = len(rows) + 1
    room_pt = FIT_MARGIN * (height_mm - lines * RULE_MM) * POINTS_PER_MM
    by_height = room_pt / (lines * ROW_HEIGHT_EM)
    widest = max(
        sum(len(cell) + 2 for cell in row[:-1]) + CUE_EM * (len(row[-1]) + 2)
        for row in [COLUMNS, *rows]
    )
    by_width = PAGE_WIDTH_MM * POINTS_PER_MM / (widest * CHARACTER_WIDTH_EM)
    return float(max(MIN_FONT_PT, min(MAX_FONT_PT, by_height, by_width)))


def profile_svg(plan: SegmentPlan, course: Course) -> str:
    """The elevation profile over the plan's stretch with its segments (module docstring)."""
    inside = (course.distance_m > plan.start_m) & (course.distance_m < plan.end_m)
    at_m = np.concatenate(([plan.start_m], course.distance_m[inside], [plan.end_m]))
    ele = np.interp(at_m, course.distance_m, course.elevation_m)
    low, high = float(ele.min()), float(ele.max())
    span = max(high - low, 10.0)
    left, right = SVG_MARGIN + 16.0, SVG_WIDTH - 8.0
    top, bottom = 22.0, SVG_HEIGHT - SVG_MARGIN

    def x(metres: float) -> float:
        return left + (right - left) * (metres - plan.start_m) / (plan.end_m - plan.start_m)

    def y(elevation: float) -> float:
        return bottom - (bottom - top) * (elevation - low) / span

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {SVG_WIDTH:.0f} {SVG_HEIGHT:.0f}" '
        'class="profile" role="img" aria-label="elevation profile with the segments">'
    ]
    for index, segment in enumerate(plan.segments):
        x0, x1 = x(segment.start_m), x(segment.end_m)
        if index % 2 == 0:
            parts.append(
                f'<rect x="{x0:.1f}" y="{top:.1f}" width="{x1 - x0:.1f}" '
                f'height="{bottom - top:.1f}" fill="{SHADE}"/>'
            )
        if x1 - x0 >= 9.0:
            parts.append(
                f'<text x="{(x0 + x1) / 2:.1f}" y="{top - 6:.1f}" text-anchor="middle" '
                f'font-size="14">{index + 1}</text>'
            )
    outline = " ".join(f"{x(m):.1f},{y(e):.1f}" for m, e in zip(at_m, ele, strict=True))
    parts.append(
        f'<polygon points="{x(plan.start_m):.1f},{bottom:.1f} {outline} '
        f'{x(plan.end_m):.1f},{bottom:.1f}" fill="{GROUND}" fill-opacity="0.55" '
        'stroke="#333" stroke-width="1.5"/>'
    )
    step_km = _tick_step_km((plan.end_m - plan.start_m) / 1000.0)
    km = np.ceil(plan.start_m / 1000.0 / step_km) * step_km
    while km * 1000.0 <= plan.end_m + 1e-6:
        xk = x(km * 1000.0)
        parts.append(
            f'<line x1="{xk:.1f}" y1="{bottom:.1f}" x2="{xk:.1f}" y2="{bottom + 6:.1f}" '
            'stroke="#333"/>'
            f'<text x="{xk:.1f}" y="{bottom + 22:.1f}" text-anchor="middle" font-size="15">'
            f"{km:g}</text>"
        )
        km += step_km
    parts.append(
        f'<text x="{left - 6:.1f}" y="{y(high) + 5:.1f}" text-anchor="end" font-size="14">'
        f"{round(high) + 0:d} m</text>"
        f'<text x="{left - 6:.1f}" y="{y(low):.1f}" text-anchor="end" font-size="14">'
        f"{round(low) + 0:d} m</text>"
        f'<text x="{right:.1f}" y="{SVG_HEIGHT - 2:.1f}" text-anchor="end" font-size="14">km</text>'
    )
    parts.append("</svg>")
    return "".join(parts)


def _tick_step_km(length_km: float) -> float:
    """A round kilometre step giving at most about 12 ticks."""
    for step in (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0):
        if length_km / step <= 12.0:
            return step
    return 100.0


def sheet_html(plan: SegmentPlan, course: Course) -> str:
    """The printable sheet of `plan` on `course` (module docstring)."""
    rows = [row_cells(index, segment) for index, segment in enumerate(plan.segments)]
    font_pt = font_size_pt(rows)
    name = html.escape(plan.name or course.name or "pacing plan")
    head = "".join(f"<th>{html.escape(column)}</th>" for column in COLUMNS)
    body = "\n".join(
        "<tr>" + "".join(f"<td>{html.escape(cell)}</td>" for cell in row) + "</tr>" for row in rows
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{name}: pacing plan</title>
<style>
@page {{ size: A4 portrait; margin: 10mm; }}
html, body {{ margin: 0; padding: 0; font-family: Helvetica, Arial, sans-serif; color: #000; }}
.sheet {{ width: {PAGE_WIDTH_MM:.0f}mm; height: {PAGE_HEIGHT_MM:.0f}mm; overflow: hidden; }}
header {{ height: {TITLE_HEIGHT_MM:.0f}mm; }}
h1 {{ font-size: 16pt; margin: 0 0 1mm 0; }}
header p {{ font-size: 11pt; margin: 0; }}
svg.profile {{ display: block; width: 100%; height: {PROFILE_HEIGHT_MM:.0f}mm; }}
table {{ border-collapse: collapse; width: 100%; margin-top: {TABLE_MARGIN_MM / 2:.0f}mm;
  font-size: {font_pt:.1f}pt; line-height: {ROW_HEIGHT_EM}; }}
th, td {{ border-bottom: {RULE_MM}mm solid #888; padding: 0 0.4em; text-align: left;
  white-space: nowrap; font-variant-numeric: tabular-nums; }}
td:nth-child(3) {{ font-weight: bold; }}
td:last-child {{ font-size: {CUE_EM}em; }}
tr {{ page-break-inside: avoid; break-inside: avoid; }}
@media print {{ .sheet {{ page-break-after: avoid; break-after: avoid; }} }}
@media screen {{ body {{ background: #eee; }}
  .sheet {{ background: #fff; margin: 5mm auto; padding: 10mm; }} }}
</style>
</head>
<body>
<div class="sheet">
<header>
<h1>{name}</h1>
<p>CP {plan.critical_power_w:.0f} W · {len(plan.segments)} segments ·
{plan.length_m / 1000:.1f} km · predicted {html.escape(plan.finish_statement())}</p>
</header>
{profile_svg(plan, course)}
<table>
<thead><tr>{head}</tr></thead>
<tbody>
{body}
</tbody>
</table>
</div>
</body>
</html>
"""
