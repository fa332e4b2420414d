"""Predicted vs actual for every recorded ride with power in ../shared/data/rides.

For each ride: CdA and Crr fitted on one part (`--fit-on`, default alternate-km), the recorded
power replayed on its own course per km, and the error on the check part taken apart into
stops, braking, wind and mass (`pacinglab.analysis.validation`). Writes the markdown tables
of docs/validation.md to stdout (or `-o FILE`): one summary row per ride, then each ride's
kilometres. The rider and bike are assumed at `--mass-kg` (the files do not say).

    PYTHONPATH=backend .venv/bin/python benchmarks/validation_report.py [--fit-on first-half]
        [--mass-kg 70] [-o report.md]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from pacinglab.analysis.validation import FIT_PARTS, MASS_RANGE_KG, validate_ride
from pacinglab.cli.output import fmt
from pacinglab.errors import InputError
from pacinglab.io import read_activity
from pacinglab.io.courses import read_course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.text import clock_text

RIDES = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "rides"
PHYSIOLOGY = Physiology(cp_w=250.0, awc_j=20_000.0)
"""Only the W' balance uses it, and the replay rides the recorded power as given."""


def _pct(summary, seconds: float) -> str:
    return fmt(summary.share_pct(seconds), "+.0f", " %")


def _row(name: str, report) -> str:
    check = report.check
    wind = (
        f"{check.wind_s:+.0f} s ({_pct(check, check.wind_s)})"
        if report.wind is not None
        else (
            "not measured"
            if report.wind_per_mps_s is None
            else f"not measured ({report.wind_per_mps_s:+.0f} s per m/s)"
        )
    )
    cells = [
        name,
        f"{check.distance_m / 1000:.1f}",
        f"{report.cda_m2:.3f} / {report.crr:.4f}",
        clock_text(check.actual_s),
        clock_text(check.predicted_s),
        f"{check.error_s:+.0f} s ({check.error_pct:+.1f} %)",
        f"{check.moving_error_pct:+.1f} %",
        f"{check.stops_s:+.0f} s ({_pct(check, check.stops_s)})",
        f"{check.braking_s:+.0f} s ({_pct(check, check.braking_s)})",
        wind,
        f"{check.mass_s_per_kg:+.1f} s/kg (±{check.mass_s:.0f} s)",
        f"{check.unexplained_s:+.0f} s ({_pct(check, check.unexplained_s)})",
    ]
    return "| " + " | ".join(cells) + " |"


def _km_table(report) -> list[str]:
    lines = [
        "| km | part | actual s | stopped s | predicted s | error s | braking s | wind s |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for km in report.kms:
        predicted = "stalls" if km.predicted_s is None else f"{km.predicted_s:.0f}"
        error = "–" if km.error_s is None else f"{km.error_s:+.0f}"
        lines.append(
            f"| {km.number} | {km.part} | {km.actual_s:.0f} | {km.stopped_s:.0f} | {predicted} "
            f"| {error} | {km.braking_s:+.1f} | {km.wind_s:+.1f} |"
        )
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fit-on", choices=FIT_PARTS, default=FIT_PARTS[0])
    parser.add_argument("--mass-kg", type=float, default=70.0, help="rider and bike, kg")
    parser.add_argument("-o", "--output", help="write the markdown here")
    args = parser.parse_args()
    if not RIDES.is_dir():
        print(f"{RIDES} is absent: nothing to report", file=sys.stderr)
        return 2
    rider = Rider(total_mass_kg=args.mass_kg, cda_m2=0.32, crr=0.004)
    summary = [
        "| ride | km checked | CdA m² / Crr | actual | predicted | error | error on moving time "
        "| stops | braking | wind | mass | unexplained |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    details, skipped = [], []
    started = time.perf_counter()
    for path in sorted(RIDES.iterdir()):
        try:
            series = read_activity(path)
            if series.power_w is None:
                skipped.append(f"{path.name}: no power")
                continue
            report = validate_ride(series, read_course(path), rider, PHYSIOLOGY, fit_on=args.fit_on)
        except InputError as error:
            skipped.append(f"{path.name}: {error}")
            continue
        summary.append(_row(path.name, report))
        details += ["", f"### {path.name}", ""]
        if report.wind is not None:
            wind = report.wind
            details.append(
                f"Wind fitted on the fit part: {wind.speed_mps:.1f} ± {wind.speed_se_mps:.1f} "
                f"m/s from {wind.from_deg:.0f}° (CdA {wind.cda_m2:.3f} m² with it)."
            )
        details += [f"Note: {note}." for note in report.notes]
        if report.fitted is not None:
            fitted = report.fitted
            details.append(
                f"Fit part (in-sample): {fitted.kms} km, actual {clock_text(fitted.actual_s)}, "
                f"predicted {clock_text(fitted.predicted_s)} ({fitted.error_pct:+.1f} %)."
            )
        details += ["", *_km_table(report)]
    lines = [
        f"Fit on {args.fit_on}, rider and bike {args.mass_kg:g} kg (assumed, "
        f"±{MASS_RANGE_KG:g} kg), calm replay; {time.perf_counter() - started:.0f} s on a loaded "
        "2-core machine.",
        "",
        *summary,
        "",
        *(f"Skipped: {reason}" for reason in skipped),
        *details,
    ]
    text = "\n".join(lines) + "\n"
    if args.output:
        Path(args.output).write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
