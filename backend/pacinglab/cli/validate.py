"""Predicted vs actual: `pacinglab validate RIDE --athlete A`."""

from __future__ import annotations

import argparse
import math
from typing import Any

from pacinglab.cli.output import EXIT_OK, fmt, print_json, print_lines
from pacinglab.cli.parser import add_command
from pacinglab.cli.ride import add_ride_options, ride_request
from pacinglab.text import clock_text

FIT_PARTS = ("alternate-km", "first-half")
"""`pacinglab.analysis.validation.FIT_PARTS`, named here so that --help imports no numerics."""
MASS_RANGE_KG = 5.0
"""`pacinglab.analysis.validation.MASS_RANGE_KG`."""


def _cmd_validate(args: argparse.Namespace) -> int:
    from pacinglab.analysis.validation import validate_ride
    from pacinglab.io import read_activity
    from pacinglab.io.courses import read_course

    series = read_activity(args.file)
    course = read_course(args.file)
    request = ride_request(args, course)
    rider, physiology, conditions = request.rider, request.physiology, request.conditions
    report = validate_ride(
        series,
        course,
        rider,
        physiology,
        conditions=conditions,
        fit_on=args.fit_on,
        mass_range_kg=args.mass_range_kg,
    )
    if args.json:
        print_json(report.to_dict())
        return EXIT_OK
    print(f"predicted vs actual: {args.file} ({course.length_m / 1000:.1f} km, {report.mode})")
    print_lines(report_lines(report))
    return EXIT_OK


def report_lines(report: Any) -> list[str]:
    """The fit, the parts' totals and error breakdown, and the per-km table, as text."""
    lines = []
    if report.fit is not None:
        fit = report.fit
        lines.append(
            f"fitted on {report.fit_on} ({fit.method}): CdA {fit.cda_m2:.3f} ± {fit.cda_se_m2:.3f} "
            f"m², Crr {fit.crr:.4f}, mass {report.mass_kg:g} kg (assumed)"
        )
        lines += [f"warning: {warning}" for warning in fit.warnings]
    else:
        lines.append(
            f"CdA {report.cda_m2:.3f} m², Crr {report.crr:.4f}, mass {report.mass_kg:g} kg"
        )
    if report.wind is not None:
        wind = report.wind
        lines.append(
            f"wind fitted: {wind.speed_mps:.1f} ± {wind.speed_se_mps:.1f} m/s from "
            f"{wind.from_deg:.0f}° with CdA {wind.cda_m2:.3f} m²"
        )
    for summary in (report.check, report.fitted):
        if summary is None:
            continue
        lines.append(
            f"{summary.part} part: {summary.kms} km, actual {clock_text(summary.actual_s)}, "
            f"predicted {clock_text(summary.predicted_s)} ({summary.error_s:+.0f} s, "
            f"{summary.error_pct:+.1f} %); against the moving time {summary.moving_error_s:+.0f} s "
            f"({summary.moving_error_pct:+.1f} %)"
        )
        parts = [
            ("stops", summary.stops_s),
            ("braking", summary.braking_s),
            ("wind", summary.wind_s),
            ("unexplained", summary.unexplained_s),
        ]
        lines.append(
            "  of which "
            + ", ".join(
                f"{name} {seconds:+.0f} s ({fmt(summary.share_pct(seconds), '.0f', ' %')})"
                for name, seconds in parts
            )
        )
        lines.append(
            f"  mass: {fmt(summary.mass_s_per_kg, '+.1f')} s/kg, ±{summary.mass_range_kg:g} kg "
            f"spans ±{fmt(summary.mass_s, '.0f')} s"
        )
    if report.wind_per_mps_s is not None and math.isfinite(report.wind_per_mps_s):
        lines.append(f"wind not measured: 1 m/s of headwind costs {report.wind_per_mps_s:.0f} s")
    lines += [f"note: {note}" for note in report.notes]
    lines.append(f"{'km':>4} {'part':>5} {'actual':>7} {'stopped':>7} {'predicted':>9} "
                 f"{'error':>6} {'braking':>7} {'wind':>6}")  # fmt: skip
    for km in report.kms:
        predicted = "stalls" if km.predicted_s is None else f"{km.predicted_s:.0f}"
        error = "–" if km.error_s is None else f"{km.error_s:+.0f}"
        lines.append(
            f"{km.number:4d} {km.part:>5} {km.actual_s:7.0f} {km.stopped_s:7.0f} {predicted:>9} "
            f"{error:>6} {km.braking_s:+7.1f} {km.wind_s:+6.1f}"
        )
    return lines


def register(commands: Any) -> None:
    """Add `pacinglab validate` to the command tree."""
    validate = add_command(
        commands,
        "validate",
        "Predicted vs actual: CdA and Crr fitted on one part of a recorded ride, its power "
        "replayed on the rest, per km, and the error taken apart into stops, braking, wind and "
        "mass.",
        "pacinglab validate ride.fit --athlete athlete.json --fit-on alternate-km",
        _cmd_validate,
    )
    validate.add_argument("file", metavar="RIDE")
    add_ride_options(validate)
    validate.add_argument(
        "--fit-on",
        choices=FIT_PARTS,
        default=FIT_PARTS[0],
        help="where CdA and Crr are fitted: the odd kilometres (checked on the even ones; the "
        "default) or the first half (checked on the second)",
    )
    validate.add_argument(
        "--mass-range-kg",
        type=float,
        default=MASS_RANGE_KG,
        help=f"how well the mass is known, ± kg (default {MASS_RANGE_KG:g})",
    )
    validate.add_argument("--json", action="store_true", help="print JSON")
