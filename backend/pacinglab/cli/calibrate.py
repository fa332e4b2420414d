"""Calibration: activity summaries, model fits (3MT, recovery, power curve), W' balance."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from pacinglab.cli.output import (
    EXIT_INPUT,
    EXIT_OK,
    fmt,
    print_json,
    print_lines,
    print_warnings,
)
from pacinglab.cli.parser import add_command, add_group
from pacinglab.errors import InputError


def _read_power_1hz(path: str) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    from pacinglab.io import power_1hz, read_activity

    series = read_activity(path)
    time_s, power_w = power_1hz(series)
    return time_s, power_w, series.repairs


def _course_hint(path: str, error: InputError) -> InputError | None:
    """`error` of a file `info` cannot read as an activity, with a pointer to `course info`
    when the file reads as a course (a course CSV has distance and elevation, no time); None
    when it does not."""
    from pacinglab.io.courses import read_course

    try:
        read_course(path)
    except InputError:
        return None
    return InputError(
        f"{error}. It reads as a course: `pacinglab info` summarises rides and tests; for a "
        f"course run `pacinglab course info {path}`"
    )


def _cmd_info(args: argparse.Namespace) -> int:
    from pacinglab.io import read_activity, summarise_activity

    try:
        activity = read_activity(args.file)
    except InputError as error:
        raise _course_hint(args.file, error) or error from None
    summary = summarise_activity(activity).to_dict()
    if args.json:
        print_json(summary)
        return EXIT_OK
    print(f"{args.file}")
    for key, value in summary.items():
        if key == "repairs":
            continue
        if value is not None:
            print(f"  {key:<22} {fmt(value) if isinstance(value, float) else value}")
    repairs = summary.get("repairs") or []
    print("  repaired:" if repairs else "  repaired: nothing")
    for repair in repairs:
        print(f"    - {repair}")
    return EXIT_OK


def _cmd_fit_3mt(args: argparse.Namespace) -> int:
    from pacinglab.physiology.three_minute_test import fit_three_minute_test

    time_s, power_w, repairs = _read_power_1hz(args.file)
    try:
        fit = fit_three_minute_test(time_s, power_w)
    except InputError as error:
        raise InputError(f"{args.file}: {error}") from None
    document = fit.to_dict()
    document["file_repairs"] = list(repairs)
    if args.update_athlete:
        from pacinglab.athlete_profile import update_athlete

        update_athlete(
            args.update_athlete, cp_w=fit.cp_w, awc_j=fit.awc_j, alpha_per_s=fit.alpha_per_s,
            cp_se_w=fit.cp_se_w, awc_se_j=fit.awc_se_j, alpha_se_per_s=fit.alpha_se_per_s,
        )  # fmt: skip
    if args.json:
        print_json(document)
        return EXIT_OK
    print(f"3-minute all-out test: {args.file}")
    print(f"  CP     {fit.cp_w:8.1f} W      (paper's last-30-s mean: {fit.cp_naive_w:.1f} W)")
    print(f"  AWC    {fit.awc_j:8.0f} J      (paper's area above CP:  {fit.awc_naive_j:.0f} J)")
    print(f"  alpha  {fit.alpha_per_s:8.4f} 1/s    Pmax = alpha·w + CP (Eq. 5)")
    print(f"  fit    R² {fit.r_squared:.4f}, residual {fit.residual_w:.1f} W RMS")
    print_warnings(fit.warnings)
    if args.update_athlete:
        print(f"  wrote cp_w, awc_j, alpha_per_s to {args.update_athlete}")
    return EXIT_OK


def _athlete_cp_awc(args: argparse.Namespace) -> tuple[float, float, float | None]:
    """CP, AWC and alpha from the flags, falling back on --athlete."""
    from pacinglab.athlete_profile import load_athlete
    from pacinglab.ranges import check_range

    cp_w, awc_j, alpha = args.cp_w, args.awc_j, args.alpha_per_s
    if args.athlete:
        profile = load_athlete(args.athlete)
        cp_w = profile.cp_w if cp_w is None else cp_w
        awc_j = profile.awc_j if awc_j is None else awc_j
        alpha = profile.alpha_per_s if alpha is None else alpha
    if cp_w is None or awc_j is None:
        raise InputError(
            "the recovery fit needs the athlete's CP and AWC: give --cp-w and --awc-j "
            "(from `pacinglab fit 3mt`), or --athlete athlete.json"
        )
    for name, value in (("cp_w", cp_w), ("awc_j", awc_j), ("alpha_per_s", alpha)):
        if value is not None:
            check_range(name, value)
    return cp_w, awc_j, alpha


def _cmd_fit_recovery(args: argparse.Namespace) -> int:
    from pacinglab.physiology.recovery import analyse_interval_test, fit_recovery_model

    cp_w, awc_j, alpha = _athlete_cp_awc(args)
    analyses = []
    for path in args.files:
        time_s, power_w, _ = _read_power_1hz(path)
        try:
            analyses.append(
                analyse_interval_test(
                    time_s, power_w, cp_w=cp_w, awc_j=awc_j, alpha_per_s=alpha, label=path
                )
            )
        except InputError as error:
            raise InputError(f"{path}: {error}") from None
    fit = fit_recovery_model(analyses)
    determined = fit.recovery_a is not None
    if determined and args.update_athlete:
        from pacinglab.athlete_profile import update_athlete

        update_athlete(
            args.update_athlete,
            cp_w=cp_w,
            awc_j=awc_j,
            recovery_a=fit.recovery_a,
            recovery_b_w=fit.recovery_b_w,
            recovery_a_se=fit.recovery_a_se,
            recovery_b_se_w=fit.recovery_b_se_w,
        )
    if args.json:
        print_json(fit.to_dict())
    else:
        print(f"Recovery model P_adj = a·P + b (Eq. 4), CP {cp_w:g} W, AWC {awc_j:g} J")
        print(f"  {'test':<40} {'P_rec W':>8} {'T_rec s':>8} {'w_rec J':>8} {'P_adj W':>8}")
        for test in fit.tests:
            flag = "  (tank refilled: left out)" if test.saturated else ""
            print(
                f"  {Path(test.label).name[:40]:<40} {test.recovery_power_w:8.1f} "
                f"{test.recovery_s:8.0f} {test.recovered_j:8.0f} "
                f"{test.adjusted_power_w:8.1f}{flag}"
            )
        if determined:
            print(f"  a = {fit.recovery_a:.4f}, b = {fit.recovery_b_w:.1f} W")
        print_warnings(fit.warnings)
    if not determined:
        print(f"pacinglab fit recovery: {fit.reason}", file=sys.stderr)
        return EXIT_INPUT
    return EXIT_OK


def _cmd_fit_curve(args: argparse.Namespace) -> int:
    from pacinglab.physiology.power_curve import fit_power_curve

    rides = [_read_power_1hz(path)[1] for path in args.files]
    fit = fit_power_curve(rides, durations_s=args.durations_s)
    document = fit.to_dict()
    if args.json:
        print_json(document)
        return EXIT_OK
    print(f"Power-duration curve from {len(rides)} ride(s)")
    print_lines(fit.summary_lines())
    print_warnings(fit.warnings)
    return EXIT_OK


def _cmd_wbal(args: argparse.Namespace) -> int:
    from pacinglab.athlete_profile import load_athlete
    from pacinglab.physiology.wbal import WBAL_MODELS, w_prime_balance

    athlete = load_athlete(args.athlete)
    _, power_w, repairs = _read_power_1hz(args.file)
    models = list(WBAL_MODELS) if args.model == "all" else [args.model]
    results = {}
    skipped = {}
    for model in models:
        try:
            results[model] = w_prime_balance(
                power_w,
                cp_w=athlete.cp_w,
                awc_j=athlete.awc_j,
                model=model,
                recovery_a=athlete.recovery_a,
                recovery_b_w=athlete.recovery_b_w,
            )
        except InputError as error:
            if args.model != "all":
                raise
            skipped[model] = str(error)
    if args.json:
        document: dict[str, Any] = {
            "file": args.file,
            "cp_w": athlete.cp_w,
            "awc_j": athlete.awc_j,
            "file_repairs": list(repairs),
        }
        if len(models) == 1:
            document.update(results[models[0]].to_dict())
        else:
            document["models"] = {name: result.to_dict() for name, result in results.items()}
            document["skipped"] = skipped
        print_json(document)
        return EXIT_OK
    print(f"W' balance: {args.file} (CP {athlete.cp_w:g} W, AWC {athlete.awc_j:g} J)")
    print(f"  {'model':<20} {'min w J':>9} {'at s':>7} {'min %AWC':>9} {'<0 s':>6} {'tau s':>7}")
    for name, result in results.items():
        print(
            f"  {name:<20} {result.min_w_j:9.0f} {result.min_time_s:7.0f} "
            f"{100 * result.min_w_j / athlete.awc_j:8.1f}% {result.time_below_zero_s:6.0f} "
            f"{fmt(result.tau_s, '7.0f')}"
        )
    for name, reason in skipped.items():
        print(f"  {name:<20} skipped: {reason}")
    print_warnings([warning for result in results.values() for warning in result.warnings])
    return EXIT_OK


def register(commands: Any) -> None:
    """Add the calibrate commands to the `pacinglab` command tree."""
    info = add_command(
        commands,
        "info",
        "Summarise an activity file (duration, power, what was repaired).",
        "pacinglab info ride.fit --json",
        _cmd_info,
    )
    info.add_argument("file", metavar="FILE", help="FIT, TCX, GPX or CSV file")
    info.add_argument("--json", action="store_true", help="print JSON")

    fit_commands = add_group(
        commands,
        "fit",
        "Fit models: 3mt, recovery, curve.",
        "Fit the athlete's models from test files.",
        metavar="MODEL",
    )

    three = add_command(
        fit_commands,
        "3mt",
        "CP, AWC and alpha (Eq. 5) from a 3-minute all-out test, found inside the recording.",
        "pacinglab fit 3mt 3mt.fit --json --update-athlete athlete.json",
        _cmd_fit_3mt,
    )
    three.add_argument("file", metavar="FILE", help="the 3MT recording (warm-up may be included)")
    _add_fit_output(three, "cp_w, awc_j, alpha_per_s")

    recovery = add_command(
        fit_commands,
        "recovery",
        "Recovery model P_adj = a·P + b (Eq. 2-4) from interval tests (the paper's Fig. 4).",
        "pacinglab fit recovery int-80W-2min.fit int-80W-6min.fit int-150W-2min.fit "
        "--cp-w 242 --awc-j 7841 --json",
        _cmd_fit_recovery,
    )
    recovery.add_argument("files", nargs="+", metavar="FILE", help="interval-test recordings")
    recovery.add_argument("--cp-w", type=float, help="critical power, W")
    recovery.add_argument("--awc-j", type=float, help="anaerobic work capacity, J")
    recovery.add_argument(
        "--alpha-per-s",
        type=float,
        help="max-power slope (Eq. 5), 1/s: corrects for the tank left at the end of the all-out",
    )
    recovery.add_argument("--athlete", metavar="ATHLETE_JSON", help="take CP, AWC, alpha from it")
    _add_fit_output(recovery, "recovery_a, recovery_b_w")

    curve = add_command(
        fit_commands,
        "curve",
        "CP and W' from rides' mean-maximal power (2- and 3-parameter models); alpha needs a 3MT.",
        "pacinglab fit curve ride1.fit ride2.fit --json",
        _cmd_fit_curve,
    )
    curve.add_argument("files", nargs="+", metavar="FILE", help="rides with power")
    curve.add_argument(
        "--durations-s",
        type=_durations,
        metavar="T1,T2,...",
        help="durations of the maximal efforts to fit, s (default: 1 s to 60 min; each model "
        "uses those in its range: 2-parameter 120–1200 s, 3-parameter 60–1200 s)",
    )
    curve.add_argument("--json", action="store_true", help="print JSON")

    wbal = add_command(
        commands,
        "wbal",
        "W' balance along a ride, with the paper's model and the Skiba and Bartram models.",
        "pacinglab wbal ride.fit --athlete athlete.json --model paper --json",
        _cmd_wbal,
    )
    wbal.add_argument("file", metavar="FILE", help="ride with power")
    wbal.add_argument("--athlete", required=True, metavar="ATHLETE_JSON", help="athlete file")
    wbal.add_argument(
        "--model",
        default="all",
        choices=["paper", "skiba-integral", "skiba-differential", "bartram", "all"],
        help="W' balance model (default: all, side by side)",
    )
    wbal.add_argument("--json", action="store_true", help="print JSON")


def _add_fit_output(parser: argparse.ArgumentParser, fitted: str) -> None:
    """--json, and --update-athlete that writes the `fitted` numbers into an athlete file."""
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--update-athlete", metavar="ATHLETE_JSON", help=f"write {fitted} into it")


def _durations(text: str) -> list[int]:
    try:
        values = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of whole seconds, e.g. 180,300,600,1200"
        ) from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: durations must be whole seconds ≥ 1")
    return values
