"""Riding a course: the accurate simulator and the replay of a recorded ride."""

from __future__ import annotations

import argparse
from typing import Any

from pacinglab.cli.courses import add_smoothing_option, read_course_file
from pacinglab.cli.output import EXIT_OK, print_json, print_lines
from pacinglab.cli.parser import add_command
from pacinglab.physics.parameters import DEFAULT_LATERAL_ACCEL_MPS2
from pacinglab.physics.splits import at_whole_km
from pacinglab.text import clock_text


def ride_request(args: argparse.Namespace, course: Any) -> Any:
    """The solve request of the athlete file and the ride flags, validated: the flags are the
    options of `pacinglab.solver.request.SolveRequest`, the same names as the API's. A flag
    left out is None (or absent), so the request takes its default and knows it was not given
    (`SolveRequest.ineffective_option_notes`)."""
    from pacinglab.athlete_profile import load_athlete
    from pacinglab.solver.request import OPTION_NAMES, SolveRequest

    options = {name: getattr(args, name) for name in OPTION_NAMES if hasattr(args, name)}
    return SolveRequest.from_options(course, load_athlete(args.athlete), options).validate()


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pacinglab.io.plans import read_power_plan
    from pacinglab.physics.simulate import constant_power_plan, simulate
    from pacinglab.ranges import check_range

    course = read_course_file(args.course, args.smoothing_m)
    request = ride_request(args, course)
    if args.plan:
        plan = read_power_plan(args.plan).power_plan(course.length_m)
    else:
        plan = constant_power_plan(course, check_range("power_w", args.power))
    result = simulate(
        course,
        request.rider,
        request.physiology,
        plan,
        conditions=request.conditions,
        v0_mps=request.v0_mps,
        w0_j=request.problem.start.w_j,
        enforce_power_limit=args.enforce_power_limit,
        speed_limits=request.speed_limits,
    )
    if args.json:
        print_json(result.to_dict())
    else:
        _print_simulation(result)
    return EXIT_OK


def _print_simulation(result: Any) -> None:
    """The ride at every whole kilometre and at its end (the finish, or where it stalled),
    interpolated in distance between the simulation's breakpoints."""
    print(f"{'km':>6} {'time':>9} {'speed km/h':>11} {'W bal J':>9}")
    marks_m, at = at_whole_km(
        result.distance_m, time_s=result.time_s, speed_mps=result.speed_mps, w_j=result.w_j
    )
    for i, mark_m in enumerate(marks_m):
        print(
            f"{mark_m / 1000:6.1f} {clock_text(at['time_s'][i]):>9} "
            f"{3.6 * at['speed_mps'][i]:11.1f} {at['w_j'][i]:9.0f}"
        )
    print(f"finish {clock_text(result.total_time_s)}; lowest W' balance {result.min_w_j:.0f} J")
    if result.stalled_at_m is not None:
        print(
            f"  the rider stalls at {result.stalled_at_m / 1000:.2f} km: the power cannot climb it"
        )
    held = "; the ride holds the limit there" if result.enforce_power_limit else ""
    for violation in result.violations:
        print(
            f"  plan exceeds the power limit from {violation.start_m / 1000:.2f} to "
            f"{violation.end_m / 1000:.2f} km (asks {violation.worst_requested_w:.0f} W, "
            f"{violation.worst_available_w:.0f} W available{held})"
        )


def _cmd_replay(args: argparse.Namespace) -> int:
    from pacinglab.analysis.replay import replay_ride
    from pacinglab.io import read_activity
    from pacinglab.io.courses import read_course

    series = read_activity(args.file)
    course = read_course(args.file)
    request = ride_request(args, course)
    report = replay_ride(
        series,
        course,
        request.rider,
        request.physiology,
        conditions=request.conditions,
        fit_cda_crr=args.fit_cda_crr,
        speed_limits=request.speed_limits,
    )
    if args.json:
        print_json(report.to_dict())
        return EXIT_OK
    print(f"replay of {args.file} ({course.length_m / 1000:.1f} km)")
    print_lines(report.summary_lines())
    return EXIT_OK


def register(commands: Any) -> None:
    """Add the ride commands to the `pacinglab` command tree."""
    sim = add_command(
        commands,
        "simulate",
        "Ride a course at a constant power or a plan with the accurate simulator (Eq. 9-10).",
        "pacinglab simulate --course stage.gpx --athlete athlete.json --power 250",
        _cmd_simulate,
    )
    add_ride_options(sim, course=True)
    source = sim.add_mutually_exclusive_group(required=True)
    source.add_argument("--power", type=float, metavar="W", help="constant pedal power, W")
    source.add_argument(
        "--plan",
        metavar="PLAN_CSV",
        help="CSV with distance_m,power_w steps (a segments CSV's start_m,power_w), 0 W on "
        "the stretches of its freewheel_m column",
    )
    sim.add_argument(
        "--v0-mps", type=float, help="start speed, m/s (default 1, a rolling start; 0.1 standing)"
    )
    sim.add_argument("--w0-j", type=float, help="start W' balance, J (default: AWC, full)")
    limit = sim.add_mutually_exclusive_group()
    limit.add_argument(
        "--enforce-power-limit",
        dest="enforce_power_limit",
        action="store_true",
        default=True,
        help="hold the ride at the power limit CP + alpha·w (Eq. 5) where the plan asks for "
        "more (the default)",
    )
    limit.add_argument(
        "--ignore-power-limit",
        dest="enforce_power_limit",
        action="store_false",
        help="ride the plan as given, even beyond the power limit and below W' = 0",
    )
    add_speed_limit_options(sim, DEFAULT_LATERAL_ACCEL_MPS2)
    sim.add_argument("--json", action="store_true", help="print JSON")

    replay = add_command(
        commands,
        "replay",
        "Replay a recorded ride: its power on its own course, predicted vs actual time; "
        "--fit-cda-crr fits CdA and Crr from it (virtual elevation).",
        "pacinglab replay ride.fit --athlete athlete.json --fit-cda-crr",
        _cmd_replay,
    )
    replay.add_argument("file", metavar="RIDE")
    add_ride_options(replay)
    replay.add_argument(
        "--fit-cda-crr", action="store_true", help="fit CdA and Crr to the ride, then replay"
    )
    add_speed_limit_options(replay, None)
    replay.add_argument("--json", action="store_true", help="print JSON")


def _grip_or_off(text: str) -> float | None:
    """--lateral-accel-mps2: a number, or off (no corner limits)."""
    if text.strip().lower() in ("off", "none", "null"):
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of m/s² or off") from None


def add_speed_limit_options(parser: argparse.ArgumentParser, grip: float | None) -> None:
    """--lateral-accel-mps2 (default `grip`; None: off unless given) and --spin-out-mps, the
    road's speed limits (`pacinglab.physics.descents`). A flag left out is no option of the
    request, which then takes its default (and counts it as not given)."""
    default = "off" if grip is None else f"{grip:g}"
    parser.add_argument(
        "--lateral-accel-mps2",
        type=_grip_or_off,
        default=argparse.SUPPRESS if grip == DEFAULT_LATERAL_ACCEL_MPS2 else grip,
        metavar="A|off",
        help="the grip of a corner, m/s²: corner speed limits sqrt(a·R) from the course's "
        f"positions and braking into them (default {default}; off: none)",
    )
    parser.add_argument(
        "--spin-out-mps",
        type=float,
        help="the speed at the top gear and cadence, m/s: pedalling adds no propulsion above it",
    )


def add_ride_options(parser: argparse.ArgumentParser, *, course: bool = False) -> None:
    """The athlete and the conditions: the options every command that rides a course takes;
    with `course`, the required --course COURSE in front of them."""
    if course:
        parser.add_argument("--course", required=True, metavar="COURSE")
        add_smoothing_option(parser)
    parser.add_argument("--athlete", required=True, metavar="ATHLETE_JSON", help="athlete file")
    parser.add_argument("--wind-speed-mps", type=float, help="wind speed, m/s (default 0)")
    parser.add_argument(
        "--wind-from-deg", type=float, help="where the wind blows from, ° (0 = N, the default)"
    )
    parser.add_argument(
        "--temperature-c",
        type=float,
        help="air temperature, °C: air density from it and the course's altitude",
    )
    parser.add_argument("--max-power-w", type=float, help="absolute power cap, W")
    parser.add_argument(
        "--wheel-inertia-kg-m2",
        type=float,
        default=0.0,
        help="both wheels' moment of inertia, kg·m² (adds I/r² to the mass that accelerates; "
        "about 0.14 for road wheels)",
    )
    parser.add_argument(
        "--trainer", action="store_true", help="on a trainer: no drag, no push downhill"
    )
    parser.add_argument(
        "--trainer-resistance-n",
        type=float,
        help="the trainer's constant resistance, N (default 15.5, the paper's CompuTrainer)",
    )
