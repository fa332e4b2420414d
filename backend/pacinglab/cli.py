"""The `pacinglab` command line.

Exit codes: 0 ok, 2 bad input (one line on stderr saying what is wrong and what to do),
1 internal error (one line; set PACINGLAB_DEBUG=1 for the traceback).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import socket
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from pacinglab import __version__
from pacinglab.errors import InputError
from pacinglab.services_errors import ServiceError
from pacinglab.text import clock_text, write_atomically

if TYPE_CHECKING:
    from sqlalchemy.orm import Session, sessionmaker

    from pacinglab.blobs import BlobStore
    from pacinglab.settings import Settings

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage mistake on one line, with where to look."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"{self.prog}: {message} (see `{self.prog} --help`)\n")


def _jsonable(value: Any) -> Any:
    """Plain JSON types: numpy arrays and scalars become lists and numbers, NaN becomes null."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _print_json(document: Any) -> None:
    print(json.dumps(_jsonable(document), indent=2, allow_nan=False))


def _fmt(value: float | None, spec: str = ".1f", unit: str = "") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:{spec}}{unit}"


def _read_power_1hz(path: str) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    from pacinglab.io import power_1hz, read_activity

    series = read_activity(path)
    time_s, power_w = power_1hz(series)
    return time_s, power_w, series.repairs


def _print_warnings(warnings: Sequence[str]) -> None:
    for warning in warnings:
        print(f"  warning: {warning}")


# --- commands -------------------------------------------------------------------------------


def _cmd_info(args: argparse.Namespace) -> int:
    from pacinglab.io import read_activity, summarise_activity

    summary = summarise_activity(read_activity(args.file)).to_dict()
    if args.json:
        _print_json(summary)
        return EXIT_OK
    print(f"{args.file}")
    for key, value in summary.items():
        if key == "repairs":
            continue
        if value is not None:
            print(f"  {key:<22} {_fmt(value) if isinstance(value, float) else value}")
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
        from pacinglab.athlete import update_athlete

        update_athlete(
            args.update_athlete, cp_w=fit.cp_w, awc_j=fit.awc_j, alpha_per_s=fit.alpha_per_s
        )
    if args.json:
        _print_json(document)
        return EXIT_OK
    print(f"3-minute all-out test: {args.file}")
    print(f"  CP     {fit.cp_w:8.1f} W      (paper's last-30-s mean: {fit.cp_naive_w:.1f} W)")
    print(f"  AWC    {fit.awc_j:8.0f} J      (paper's area above CP:  {fit.awc_naive_j:.0f} J)")
    print(f"  alpha  {fit.alpha_per_s:8.4f} 1/s    Pmax = alpha·w + CP (Eq. 5)")
    print(f"  fit    R² {fit.r_squared:.4f}, residual {fit.residual_w:.1f} W RMS")
    _print_warnings(fit.warnings)
    if args.update_athlete:
        print(f"  wrote cp_w, awc_j, alpha_per_s to {args.update_athlete}")
    return EXIT_OK


def _athlete_cp_awc(args: argparse.Namespace) -> tuple[float, float, float | None]:
    """CP, AWC and alpha from the flags, falling back on --athlete."""
    from pacinglab.athlete import load_athlete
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
        from pacinglab.athlete import update_athlete

        update_athlete(
            args.update_athlete,
            cp_w=cp_w,
            awc_j=awc_j,
            recovery_a=fit.recovery_a,
            recovery_b_w=fit.recovery_b_w,
        )
    if args.json:
        _print_json(fit.to_dict())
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
        _print_warnings(fit.warnings)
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
        _print_json(document)
        return EXIT_OK
    print(f"Power-duration curve from {len(rides)} ride(s)")
    for line in fit.summary_lines():
        print(f"  {line}")
    _print_warnings(fit.warnings)
    return EXIT_OK


def _cmd_wbal(args: argparse.Namespace) -> int:
    from pacinglab.athlete import load_athlete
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
        _print_json(document)
        return EXIT_OK
    print(f"W' balance: {args.file} (CP {athlete.cp_w:g} W, AWC {athlete.awc_j:g} J)")
    print(f"  {'model':<20} {'min w J':>9} {'at s':>7} {'min %AWC':>9} {'<0 s':>6} {'tau s':>7}")
    for name, result in results.items():
        print(
            f"  {name:<20} {result.min_w_j:9.0f} {result.min_time_s:7.0f} "
            f"{100 * result.min_w_j / athlete.awc_j:8.1f}% {result.time_below_zero_s:6.0f} "
            f"{_fmt(result.tau_s, '7.0f')}"
        )
    for name, reason in skipped.items():
        print(f"  {name:<20} skipped: {reason}")
    return EXIT_OK


def _cmd_course_info(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import read_course
    from pacinglab.physics.course import course_summary

    summary = course_summary(read_course(args.file))
    if args.json:
        _print_json(summary)
        return EXIT_OK
    print(f"{args.file}")
    print(f"  length        {summary['length_m'] / 1000:8.2f} km   ({summary['points']} points)")
    print(
        f"  climbing      {summary['climbing_m']:8.0f} m    "
        f"(raw {summary['raw_climbing_m']:.0f} m before cleaning)"
    )
    low, high = 100 * summary["min_grade"], 100 * summary["max_grade"]
    print(f"  grade         {low:+7.1f} % to {high:+.1f} %")
    for repair in summary["repairs"]:
        print(f"  repaired: {repair}")
    return EXIT_OK


def _cmd_course_export(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import read_course, write_course

    course = read_course(args.file)
    write_course(course, args.output, args.format)
    print(f"wrote {args.output} ({course.length_m / 1000:.2f} km, {course.points} points)")
    return EXIT_OK


def _ride_setup(args: argparse.Namespace, course: Any) -> tuple[Any, Any, Any]:
    """Rider, physiology and conditions from the athlete file and the ride flags."""
    from pacinglab.athlete import load_athlete, physiology_of, rider_of
    from pacinglab.physics.dynamics import air_density_kg_m3
    from pacinglab.physics.parameters import Conditions
    from pacinglab.ranges import check_range

    profile = load_athlete(args.athlete)
    density = None
    if args.temperature_c is not None:
        check_range("temperature_c", args.temperature_c)
        altitude_m = float(np.mean(course.elevation_m))
        density = air_density_kg_m3(altitude_m, args.temperature_c)
    if args.max_power_w is not None:
        check_range("power_w", args.max_power_w)
    for name in ("wind_speed_mps", "wind_from_deg", "trainer_resistance_n"):
        check_range(name, getattr(args, name))
    conditions = Conditions(
        wind_speed_mps=args.wind_speed_mps,
        wind_from_deg=args.wind_from_deg,
        trainer=args.trainer,
        trainer_resistance_n=args.trainer_resistance_n,
    )
    rider = rider_of(profile, air_density_kg_m3=density)
    if args.wheel_inertia_kg_m2:
        inertia = check_range("wheel_inertia_kg_m2", args.wheel_inertia_kg_m2)
        rider = dataclasses.replace(rider, wheel_inertia_kg_m2=inertia)
    return rider, physiology_of(profile, max_power_w=args.max_power_w), conditions


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import read_course
    from pacinglab.io.plans import read_power_plan
    from pacinglab.physics.simulate import PowerPlan, constant_power_plan, simulate
    from pacinglab.ranges import check_range

    course = read_course(args.course)
    rider, physiology, conditions = _ride_setup(args, course)
    if args.plan:
        starts_m, power_w = read_power_plan(args.plan)
        if starts_m[-1] >= course.length_m:
            raise InputError(
                f"{args.plan}: its last step starts at {starts_m[-1]:g} m, beyond the "
                f"{course.length_m:.0f} m course"
            )
        plan = PowerPlan(distance_m=np.append(starts_m, course.length_m), power_w=power_w)
    else:
        plan = constant_power_plan(course, check_range("power_w", args.power))
    v0_mps = check_range("v0_mps", args.v0_mps)
    w0_j = physiology.awc_j if args.w0_j is None else args.w0_j
    if not 0.0 <= w0_j <= physiology.awc_j:
        raise InputError(f"w0_j = {w0_j:g} J is outside 0–{physiology.awc_j:g} J (the AWC)")
    result = simulate(
        course,
        rider,
        physiology,
        plan,
        conditions=conditions,
        v0_mps=v0_mps,
        w0_j=w0_j,
        enforce_power_limit=args.enforce_power_limit,
    )
    if args.json:
        _print_json(result.to_dict())
    else:
        _print_simulation(result, course)
    return EXIT_OK


def _print_simulation(result: Any, course: Any) -> None:
    print(f"{'km':>6} {'time':>9} {'speed km/h':>11} {'W bal J':>9}")
    marks = [*np.arange(1000.0, course.length_m, 1000.0), result.distance_m[-1]]
    for mark in marks:
        i = int(np.searchsorted(result.distance_m, mark))
        i = min(i, len(result.distance_m) - 1)
        print(
            f"{result.distance_m[i] / 1000:6.1f} {clock_text(result.time_s[i]):>9} "
            f"{3.6 * result.speed_mps[i]:11.1f} {result.w_j[i]:9.0f}"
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
    from pacinglab.io import read_activity
    from pacinglab.io.courses import read_course
    from pacinglab.physics.replay import replay_ride

    series = read_activity(args.file)
    course = read_course(args.file)
    rider, physiology, conditions = _ride_setup(args, course)
    report = replay_ride(
        series, course, rider, physiology, conditions=conditions, fit_cda_crr=args.fit_cda_crr
    )
    if args.json:
        _print_json(report.to_dict())
        return EXIT_OK
    print(f"replay of {args.file} ({course.length_m / 1000:.1f} km)")
    for line in report.summary_lines():
        print(f"  {line}")
    return EXIT_OK


def _cmd_solve(args: argparse.Namespace) -> int:
    from pacinglab.io.courses import read_course
    from pacinglab.ranges import check_range
    from pacinglab.solver.solve import solve

    course = read_course(args.course)
    rider, physiology, conditions = _ride_setup(args, course)
    check_range("v0_mps", args.v0_mps)
    grid = {
        name: getattr(args, name)
        for name in ("step_m", "v_nodes", "w_nodes", "u_nodes")
        if getattr(args, name) is not None
    }
    solution = solve(
        course,
        rider,
        physiology,
        conditions=conditions,
        preset=args.preset,
        v0_mps=args.v0_mps,
        w0_j=args.w0_j,
        from_distance_m=args.from_distance_m,
        **grid,
    )
    document = solution.to_dict()
    if args.output:
        write_atomically(args.output, json.dumps(_jsonable(document), allow_nan=False) + "\n")
    if args.json:
        _print_json(document)
        return EXIT_OK
    compiled = (
        f"; kernels compiled in {solution.compile_s:.2f} s" if solution.compile_s >= 0.01 else ""
    )
    print(f"optimal pacing on {args.course} ({args.preset} grid, solved in "
          f"{solution.solve_time_s:.2f} s{compiled})")  # fmt: skip
    print(f"{'km':>6} {'time':>9} {'avg W':>6} {'km/h':>6} {'W bal J':>8}  modes")
    edges = solution.distance_m
    marks = [*np.arange(np.ceil(edges[0] / 1000 + 1e-9) * 1000, edges[-1], 1000.0), edges[-1]]
    start = 0
    for mark in marks:
        end = int(np.searchsorted(edges, mark - 1e-6))
        end = max(end, start + 1)
        steps = slice(start, end)
        lengths = np.diff(edges[start : end + 1])
        seconds = np.diff(solution.time_s[start : end + 1])
        mean_power = float(np.sum(solution.power_w[steps] * seconds) / max(seconds.sum(), 1e-9))
        modes = sorted(set(solution.mode[steps]), key=solution.mode[steps].index)
        speed = 3.6 * lengths.sum() / max(seconds.sum(), 1e-9)
        print(
            f"{edges[end] / 1000:6.1f} {clock_text(solution.time_s[end]):>9} {mean_power:6.0f} "
            f"{speed:6.1f} {solution.w_j[end]:8.0f}  {','.join(modes)}"
        )
        start = end
    print(f"finish {clock_text(solution.total_time_s)} ({solution.total_time_s:.1f} s)")
    for note in solution.notes:
        print(f"  note: {note}")
    if args.output:
        print(f"wrote {args.output}")
    return EXIT_OK


def _cmd_compare(args: argparse.Namespace) -> int:
    from pacinglab.io import read_activity
    from pacinglab.io.courses import read_course
    from pacinglab.solver.baselines import best_constant_power
    from pacinglab.solver.compare import RideTrace, compare_rides
    from pacinglab.solver.solve import solve

    course = read_course(args.course)
    rider, physiology, conditions = _ride_setup(args, course)
    optimal = solve(course, rider, physiology, conditions=conditions, preset=args.preset)
    constant = best_constant_power(course, rider, physiology, conditions=conditions)
    reference = RideTrace.from_solution(optimal)
    comparisons = {
        "constant-power": compare_rides(
            reference,
            RideTrace.from_simulation(constant.simulation),
            labels=("optimal", "constant-power"),
            course=course,
        )
    }
    if args.ride:
        recorded = RideTrace.from_recording(read_activity(args.ride), course, physiology=physiology)
        comparisons["self-paced"] = compare_rides(
            reference, recorded, labels=("optimal", "self-paced"), course=course
        )
    if args.json:
        _print_json(
            {
                "optimal": optimal.to_dict(),
                "constant_power": constant.to_dict(),
                "comparisons": {name: c.to_dict() for name, c in comparisons.items()},
            }
        )
        return EXIT_OK
    print(f"optimal ({args.preset} grid)   {clock_text(optimal.total_time_s)}")
    print(
        f"best constant power  {clock_text(constant.total_time_s)} at {constant.power_w:.1f} W "
        f"(+{constant.total_time_s - optimal.total_time_s:.0f} s)"
    )
    for name, comparison in comparisons.items():
        print(f"\n{name} against the optimal:")
        for line in comparison.summary_lines():
            print(f"  {line}")
    return EXIT_OK


def _cmd_athlete_init(args: argparse.Namespace) -> int:
    from pacinglab.athlete import ATHLETE_NUMBERS, parse_athlete, save_athlete

    path = Path(args.output)
    if path.exists() and not args.force:
        raise InputError(f"{path} exists; pass --force to overwrite it")
    values = {k: getattr(args, k) for k in ATHLETE_NUMBERS if getattr(args, k) is not None}
    if args.name:
        values["name"] = args.name
    profile = parse_athlete(values, source="athlete")
    save_athlete(profile, path)
    print(f"wrote {path}")
    return EXIT_OK


def _cmd_athlete_check(args: argparse.Namespace) -> int:
    from pacinglab.athlete import load_athlete

    profile = load_athlete(args.file)
    if args.json:
        _print_json(profile.model_dump())
    else:
        print(f"{args.file}: valid")
        for key, value in profile.model_dump().items():
            print(f"  {key:<24} {value}")
    return EXIT_OK


# --- operating the web service --------------------------------------------------------------


def _settings() -> Settings:
    """The service's settings from the `PACINGLAB_*` environment; InputError when refused."""
    from pydantic import ValidationError

    from pacinglab.settings import Settings

    try:
        return Settings()
    except ValidationError as error:
        first = error.errors()[0]
        message = str(first["msg"]).removeprefix("Value error, ")
        if first["loc"]:
            message = f"PACINGLAB_{str(first['loc'][0]).upper()}: {message}"
        raise InputError(message) from None


def _shown_url(url: str) -> str:
    """A database URL with its password hidden, for printing."""
    from sqlalchemy.engine.url import make_url

    return make_url(url).render_as_string(hide_password=True)


def _database_revision(settings: Settings) -> str | None:
    """The Alembic revision the database is at (None before the first migration)."""
    from alembic.migration import MigrationContext
    from sqlalchemy.exc import OperationalError

    from pacinglab.db import make_engine

    engine = make_engine(settings.url)
    try:
        with engine.connect() as connection:
            return MigrationContext.configure(connection).get_current_revision()
    except OperationalError as error:
        raise _unreachable(settings, error) from None
    finally:
        engine.dispose()


def _unreachable(settings: Settings, error: Exception) -> InputError:
    """The one-line error for a database that cannot be opened."""
    reason = str(getattr(error, "orig", None) or error).strip().splitlines()[0]
    return InputError(
        f"cannot open the database {_shown_url(settings.url)} ({reason}); "
        "check PACINGLAB_DATABASE_URL or PACINGLAB_DATA_DIR"
    )


def _upgrade(settings: Settings) -> None:
    """Bring the database to the newest revision; InputError when it cannot be opened."""
    from sqlalchemy.exc import OperationalError

    from pacinglab.db import upgrade_database

    try:
        upgrade_database(settings)
    except OperationalError as error:
        raise _unreachable(settings, error) from None


@contextmanager
def _database(
    settings: Settings, *, create: bool = True
) -> Iterator[tuple[sessionmaker[Session], BlobStore]]:
    """Sessions and the blob folder of the database of `settings`, migrated to the newest
    revision first. With `create` False, a SQLite file that does not exist yet is refused
    (the command was most likely run outside the folder of the service's data)."""
    from pacinglab.blobs import BlobStore
    from pacinglab.db import make_engine, make_session_factory

    if not create and not _has_database(settings):
        raise InputError(
            f"there is no database at {_shown_url(settings.url)}; run the command in the "
            "folder where `make run` or `pacinglab db upgrade` made it, set PACINGLAB_DATA_DIR, "
            "or create it with `pacinglab db upgrade`"
        )
    _upgrade(settings)
    engine = make_engine(settings.url)
    try:
        yield make_session_factory(engine), BlobStore(settings.blob_dir)
    finally:
        engine.dispose()


def _cmd_db_upgrade(args: argparse.Namespace) -> int:
    from alembic.script import ScriptDirectory

    from pacinglab.db.migrate import alembic_config

    settings = _settings()
    before = _database_revision(settings) if _has_database(settings) else None
    _upgrade(settings)
    after = _database_revision(settings)
    head = ScriptDirectory.from_config(alembic_config(settings.url)).get_current_head()
    where = _shown_url(settings.url)
    marker = " (head)" if after == head else ""
    if before == after:
        print(f"{where} is already at revision {after}{marker}")
    else:
        print(f"{where} upgraded from revision {before or 'none'} to {after}{marker}")
    return EXIT_OK


def _has_database(settings: Settings) -> bool:
    """False for a SQLite file that does not exist yet (no revision to report)."""
    from sqlalchemy.engine.url import make_url

    parsed = make_url(settings.url)
    if parsed.get_backend_name() != "sqlite" or not parsed.database:
        return True
    return parsed.database == ":memory:" or Path(parsed.database).exists()


def _cmd_users_create(args: argparse.Namespace) -> int:
    from pacinglab.db import transaction
    from pacinglab.users import service as users_service

    settings = _settings()
    password = args.password if args.password is not None else _ask_password()
    with (
        _database(settings, create=False) as (session_factory, _),
        transaction(session_factory) as db_session,
    ):
        user = users_service.create(
            db_session=db_session, email=args.email, password=password, role=args.role
        )
    print(f"created {user.role} {user.email} with id {user.id}")
    return EXIT_OK


def _ask_password() -> str:
    """A new password typed twice at the terminal (without echo)."""
    import getpass

    if not sys.stdin.isatty():
        raise InputError("give --password, or run the command at a terminal to type it")
    password = getpass.getpass("password: ")
    if getpass.getpass("again: ") != password:
        raise InputError("the two passwords differ; run the command again")
    return password


def _cmd_tokens_create(args: argparse.Namespace) -> int:
    from pacinglab.db import transaction
    from pacinglab.users import service as users_service

    settings = _settings()
    with (
        _database(settings, create=False) as (session_factory, _),
        transaction(session_factory) as db_session,
    ):
        user = users_service.get_by_email(db_session=db_session, email=args.email)
        if user is None:
            raise InputError(
                f"no user {args.email.strip().lower()} in {_shown_url(settings.url)}; create "
                f"one with `pacinglab users create --email {args.email.strip()} --role coach`"
            )
        row, token = users_service.create_token(db_session=db_session, user=user, name=args.name)
    print(
        f"API token {row.name!r} (id {row.id}) for {user.email}; it is shown once, keep it secret "
        "and send it as `Authorization: Bearer TOKEN`:",
        file=sys.stderr,
    )
    print(token)
    return EXIT_OK


def _cmd_seed(args: argparse.Namespace) -> int:
    import secrets

    from pacinglab.db import transaction
    from pacinglab.seed import seed_demo
    from pacinglab.users import service as users_service

    settings = _settings()
    lines: list[str] = []
    with (
        _database(settings) as (session_factory, blob_store),
        transaction(session_factory) as db_session,
    ):
        seeded = seed_demo(db_session=db_session, blob_store=blob_store, echo=lines.append)
        if args.reset_password and seeded.password is None:
            password = secrets.token_urlsafe(12)
            coach = users_service.get(db_session=db_session, user_id=seeded.coach_id)
            users_service.set_password(db_session=db_session, user=coach, password=password)
            lines = [line for line in lines if not line.startswith("demo coach:")]
            lines.insert(0, f"demo coach: {coach.email}  new password: {password}  (shown once)")
        elif seeded.password is None:
            lines.append(
                "  (forgot it? `pacinglab seed --reset-password` sets and prints a new one)"
            )
    for line in lines:
        print(line)
    print(
        f"demo data ready: coach id {seeded.coach_id}, athlete id {seeded.athlete_id}, "
        f"course id {seeded.course_id} in {_shown_url(settings.url)}"
    )
    return EXIT_OK


def _listening_socket(host: str, port: int) -> socket.socket:
    """A socket bound to host:port, so that a taken port is reported before anything starts."""
    import errno

    try:
        family, kind, protocol, _, address = socket.getaddrinfo(
            host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )[0]
    except socket.gaierror as error:
        raise InputError(
            f"cannot listen on host {host!r} ({error.strerror}); try 127.0.0.1"
        ) from None
    listener = socket.socket(family, kind, protocol)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind(address)
    except OSError as error:
        listener.close()
        if error.errno == errno.EADDRINUSE:
            raise InputError(
                f"port {port} on {host} is already in use; stop the program using it "
                f"or pass --port {port + 1}"
            ) from None
        raise InputError(f"cannot listen on {host}:{port} ({error.strerror})") from None
    listener.set_inheritable(True)
    return listener


def _cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from pacinglab.settings import DEVELOPMENT_SECRET_KEY

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port {args.port} is not a TCP port (0–65535; 0 picks a free one)")
    settings = _settings()
    listener = _listening_socket(args.host, args.port)
    try:
        from pacinglab.api.app import create_app

        _upgrade(settings)
        app = create_app(settings)
        host, port = listener.getsockname()[:2]
        url = f"http://{f'[{host}]' if ':' in host else host}:{port}"
        print(f"PacingLab {__version__} serving {url} (API docs {url}/docs); Ctrl-C stops it")
        print(f"  database {_shown_url(settings.url)}, uploads in {settings.blob_dir}")
        if settings.secret_key == DEVELOPMENT_SECRET_KEY and host not in ("127.0.0.1", "::1"):
            print(
                "  warning: reachable beyond this machine with the published development secret; "
                "set PACINGLAB_ENV=production and PACINGLAB_SECRET_KEY"
            )
        sys.stdout.flush()
        config = uvicorn.Config(
            app, host=args.host, port=port, log_level=args.log_level, access_log=args.access_log
        )
        # uvicorn raises Ctrl-C again once it has shut down cleanly: that is a normal stop
        with suppress(KeyboardInterrupt):
            uvicorn.Server(config).run(sockets=[listener])
    finally:
        listener.close()
    return EXIT_OK


# --- parser ---------------------------------------------------------------------------------


def _add(
    subparsers: Any, name: str, help_text: str, example: str, handler: Callable[..., int]
) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        name,
        help=help_text,
        description=help_text,
        epilog=f"example:\n  {example}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.set_defaults(handler=handler)
    return parser


def build_parser() -> argparse.ArgumentParser:
    """The whole command tree; every subcommand's --help ends with an example."""
    parser = _Parser(
        prog="pacinglab",
        description="Calibrate a cyclist's fatigue and recovery models, analyse rides, plan "
        "the pacing, and run the web service.",
        epilog="Exit codes: 0 ok, 2 bad input, 1 internal error. "
        "Run `pacinglab COMMAND --help` for each command.",
    )
    parser.add_argument("--version", action="version", version=f"pacinglab {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    info = _add(
        commands,
        "info",
        "Summarise an activity file (duration, power, what was repaired).",
        "pacinglab info ride.fit --json",
        _cmd_info,
    )
    info.add_argument("file", metavar="FILE", help="FIT, TCX, GPX or CSV file")
    info.add_argument("--json", action="store_true", help="print JSON")

    fit = commands.add_parser(
        "fit",
        help="Fit models: 3mt, recovery, curve.",
        description=("Fit the athlete's models from test files."),
    )
    fit_commands = fit.add_subparsers(dest="fit_command", metavar="MODEL", parser_class=_Parser)
    fit.set_defaults(handler=lambda _args: _missing_subcommand(fit))

    three = _add(
        fit_commands,
        "3mt",
        "CP, AWC and alpha (Eq. 5) from a 3-minute all-out test, found inside the recording.",
        "pacinglab fit 3mt 3mt.fit --json --update-athlete athlete.json",
        _cmd_fit_3mt,
    )
    three.add_argument("file", metavar="FILE", help="the 3MT recording (warm-up may be included)")
    three.add_argument("--json", action="store_true", help="print JSON")
    three.add_argument(
        "--update-athlete", metavar="ATHLETE_JSON", help="write cp_w, awc_j, alpha_per_s into it"
    )

    recovery = _add(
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
    recovery.add_argument("--json", action="store_true", help="print JSON")
    recovery.add_argument(
        "--update-athlete", metavar="ATHLETE_JSON", help="write recovery_a, recovery_b_w into it"
    )

    curve = _add(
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

    wbal = _add(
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

    course = commands.add_parser(
        "course", help="Import, inspect and export courses.", description="Courses."
    )
    course_commands = course.add_subparsers(
        dest="course_command", metavar="ACTION", parser_class=_Parser
    )
    course.set_defaults(handler=lambda _args: _missing_subcommand(course))
    course_info = _add(
        course_commands,
        "info",
        "Length, climbing (raw and cleaned), grades and repairs of a course "
        "(GPX, TCX, FIT, GeoJSON, CSV, or a ride).",
        "pacinglab course info stage.geojson --json",
        _cmd_course_info,
    )
    course_info.add_argument("file", metavar="FILE")
    course_info.add_argument("--json", action="store_true", help="print JSON")
    export = _add(
        course_commands,
        "export",
        "Write the cleaned course as CSV, GPX or GeoJSON.",
        "pacinglab course export stage.gpx --format csv -o stage.csv",
        _cmd_course_export,
    )
    export.add_argument("file", metavar="FILE")
    export.add_argument("--format", required=True, choices=["csv", "gpx", "geojson"])
    export.add_argument("-o", "--output", required=True, metavar="OUT")

    sim = _add(
        commands,
        "simulate",
        "Ride a course at a constant power or a plan with the accurate simulator (Eq. 9-10).",
        "pacinglab simulate --course stage.gpx --athlete athlete.json --power 250",
        _cmd_simulate,
    )
    sim.add_argument("--course", required=True, metavar="COURSE")
    _add_ride_options(sim)
    source = sim.add_mutually_exclusive_group(required=True)
    source.add_argument("--power", type=float, metavar="W", help="constant pedal power, W")
    source.add_argument("--plan", metavar="PLAN_CSV", help="CSV with distance_m,power_w steps")
    sim.add_argument("--v0-mps", type=float, default=1.0, help="start speed, m/s (default 1)")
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
    sim.add_argument("--json", action="store_true", help="print JSON")

    replay = _add(
        commands,
        "replay",
        "Replay a recorded ride: its power on its own course, predicted vs actual time; "
        "--fit-cda-crr fits CdA and Crr from it (virtual elevation).",
        "pacinglab replay ride.fit --athlete athlete.json --fit-cda-crr",
        _cmd_replay,
    )
    replay.add_argument("file", metavar="RIDE")
    _add_ride_options(replay)
    replay.add_argument(
        "--fit-cda-crr", action="store_true", help="fit CdA and Crr to the ride, then replay"
    )
    replay.add_argument("--json", action="store_true", help="print JSON")

    solve_parser = _add(
        commands,
        "solve",
        "The minimum-time pacing plan (Eq. 11-12) by dynamic programming over speed and W' "
        "balance; re-plan from a mid-course state with --from-distance-m, --v0-mps, --w0-j.",
        "pacinglab solve --course stage.gpx --athlete athlete.json --preset default -o plan.json",
        _cmd_solve,
    )
    solve_parser.add_argument("--course", required=True, metavar="COURSE")
    _add_ride_options(solve_parser)
    solve_parser.add_argument(
        "--preset",
        default="default",
        choices=["paper", "default", "fine"],
        help="grid: paper (the paper's 32×100×298, 100 m), default, fine",
    )
    solve_parser.add_argument(
        "--v0-mps", type=float, default=1.0, help="speed at the start, m/s (default 1)"
    )
    solve_parser.add_argument("--w0-j", type=float, help="W' balance at the start, J (default AWC)")
    solve_parser.add_argument(
        "--from-distance-m", type=float, default=0.0, help="re-plan from this distance, m"
    )
    solve_parser.add_argument("--step-m", type=float, help="DP step length, m (overrides preset)")
    solve_parser.add_argument("--v-nodes", type=int, help="speed nodes (overrides preset)")
    solve_parser.add_argument("--w-nodes", type=int, help="W' balance nodes (overrides preset)")
    solve_parser.add_argument("--u-nodes", type=int, help="power nodes (overrides preset)")
    solve_parser.add_argument("--json", action="store_true", help="print the solution JSON")
    solve_parser.add_argument(
        "-o", "--output", metavar="RESULT_JSON", help="write the solution JSON (versioned format)"
    )

    compare = _add(
        commands,
        "compare",
        "The optimal plan against the best constant power and, with --ride, a self-paced ride on "
        "the same course: the time lost per km and why (the paper's Fig. 10).",
        "pacinglab compare --course stage.gpx --athlete athlete.json --ride my-ride.fit",
        _cmd_compare,
    )
    compare.add_argument("--course", required=True, metavar="COURSE")
    _add_ride_options(compare)
    compare.add_argument("--ride", metavar="RIDE", help="a recorded ride of the same course")
    compare.add_argument(
        "--preset", default="default", choices=["paper", "default", "fine"], help="solver grid"
    )
    compare.add_argument("--json", action="store_true", help="print JSON")

    athlete = commands.add_parser(
        "athlete", help="Create or check an athlete.json.", description="Manage athlete files."
    )
    athlete_commands = athlete.add_subparsers(
        dest="athlete_command", metavar="ACTION", parser_class=_Parser
    )
    athlete.set_defaults(handler=lambda _args: _missing_subcommand(athlete))
    init = _add(
        athlete_commands,
        "init",
        "Write a new athlete.json (physics defaults: 70 kg rider, 8 kg bike, CdA 0.32 m²).",
        "pacinglab athlete init -o athlete.json --cp-w 242 --awc-j 7841 --mass-kg 62",
        _cmd_athlete_init,
    )
    init.add_argument("-o", "--output", default="athlete.json", help="file to write")
    init.add_argument("--force", action="store_true", help="overwrite an existing file")
    init.add_argument("--name", help="athlete's name")
    from pacinglab.athlete import ATHLETE_NUMBERS
    from pacinglab.ranges import range_text

    for key in ATHLETE_NUMBERS:
        flag = "--" + key.replace("_", "-")
        init.add_argument(flag, dest=key, type=float, help=range_text(key))
    check = _add(
        athlete_commands,
        "check",
        "Validate an athlete.json and print it with its defaults filled in.",
        "pacinglab athlete check athlete.json",
        _cmd_athlete_check,
    )
    check.add_argument("file", metavar="ATHLETE_JSON")
    check.add_argument("--json", action="store_true", help="print JSON")

    serve = _add(
        commands,
        "serve",
        "Run the web service: migrate the database, then serve the API, the dashboard and "
        "/docs with uvicorn (settings from PACINGLAB_* variables; see docs/api.md).",
        "pacinglab serve --host 127.0.0.1 --port 8000",
        _cmd_serve,
    )
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (127.0.0.1)")
    serve.add_argument(
        "--port", type=int, default=8000, help="TCP port (default 8000; 0 picks a free one)"
    )
    serve.add_argument(
        "--log-level",
        default="info",
        choices=["critical", "error", "warning", "info", "debug"],
        help="uvicorn's log level (default info: one line per request)",
    )
    serve.add_argument(
        "--no-access-log",
        dest="access_log",
        action="store_false",
        help="no line per request (errors and start-up are still logged): formatting and "
        "writing the line is about a third of the server's work on a cached GET; use it "
        "behind a proxy that keeps its own access log",
    )

    users = commands.add_parser(
        "users", help="Create accounts of the web service.", description="Accounts."
    )
    users_commands = users.add_subparsers(
        dest="users_command", metavar="ACTION", parser_class=_Parser
    )
    users.set_defaults(handler=lambda _args: _missing_subcommand(users))
    users_create = _add(
        users_commands,
        "create",
        "Create a coach or athlete account (prints its id and email); without --password it "
        "is asked for at the terminal.",
        "pacinglab users create --email coach@example.org --role coach --password 'long secret'",
        _cmd_users_create,
    )
    users_create.add_argument("--email", required=True, help="the sign-in address")
    users_create.add_argument("--role", required=True, choices=["coach", "athlete"])
    users_create.add_argument("--password", help="at least 10 characters")

    tokens = commands.add_parser(
        "tokens", help="Create API tokens.", description="API tokens of the web service."
    )
    tokens_commands = tokens.add_subparsers(
        dest="tokens_command", metavar="ACTION", parser_class=_Parser
    )
    tokens.set_defaults(handler=lambda _args: _missing_subcommand(tokens))
    tokens_create = _add(
        tokens_commands,
        "create",
        "Create an API token for a user; the token alone is printed on standard output "
        "(its last line), for `Authorization: Bearer TOKEN`.",
        "pacinglab tokens create --email coach@example.org --name laptop",
        _cmd_tokens_create,
    )
    tokens_create.add_argument("--email", required=True, help="the user's sign-in address")
    tokens_create.add_argument("--name", default="cli", help="what the token is for (cli)")

    db = commands.add_parser(
        "db", help="Migrate the database.", description="The web service's database."
    )
    db_commands = db.add_subparsers(dest="db_command", metavar="ACTION", parser_class=_Parser)
    db.set_defaults(handler=lambda _args: _missing_subcommand(db))
    _add(
        db_commands,
        "upgrade",
        "Run the Alembic migrations up to the newest revision and print it (safe to repeat; "
        "the database is PACINGLAB_DATABASE_URL, by default SQLite in PACINGLAB_DATA_DIR).",
        "pacinglab db upgrade && pacinglab serve",
        _cmd_db_upgrade,
    )

    seed = _add(
        commands,
        "seed",
        "Add the demo coach (its password is printed once), the athlete Table II Sub 14 and a "
        "rolling 20 km course; a second run changes nothing.",
        "pacinglab seed && pacinglab serve",
        _cmd_seed,
    )
    seed.add_argument(
        "--reset-password",
        action="store_true",
        help="give the existing demo coach a new password and print it",
    )
    return parser


def _add_ride_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--athlete", required=True, metavar="ATHLETE_JSON", help="athlete file")
    parser.add_argument("--wind-speed-mps", type=float, default=0.0, help="wind speed, m/s")
    parser.add_argument(
        "--wind-from-deg", type=float, default=0.0, help="where the wind blows from, ° (0 = N)"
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
        default=15.5,
        help="the trainer's constant resistance, N (default 15.5, the paper's CompuTrainer)",
    )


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


def _missing_subcommand(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return EXIT_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `pacinglab` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "handler"):
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    try:
        return args.handler(args)
    except (InputError, ServiceError) as error:
        print(f"pacinglab: {error}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as error:
        if os.environ.get("PACINGLAB_DEBUG"):
            traceback.print_exc()
        print(
            f"pacinglab: internal error ({type(error).__name__}: {error}); "
            "set PACINGLAB_DEBUG=1 for details and report it",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
