"""Ranges of every number a user gives, with its unit, and the messages that refuse the rest."""

from __future__ import annotations

import math
from collections.abc import Iterable

from pacinglab.errors import FieldError, InputError

# field: (lowest, highest, unit) — ranges wide enough for any adult rider, narrow enough to
# catch a unit mistake (kJ for J, a CdA typed without its decimal point).
RANGES: dict[str, tuple[float, float, str]] = {
    # the athlete file
    "cp_w": (50.0, 700.0, "W"),
    "awc_j": (500.0, 60000.0, "J"),
    "alpha_per_s": (0.001, 0.5, "1/s"),
    "recovery_a": (0.0, 1.0, ""),
    "recovery_b_w": (0.0, 700.0, "W"),
    "p_get_w": (30.0, 700.0, "W"),
    "mass_kg": (30.0, 150.0, "kg"),
    "bike_mass_kg": (3.0, 40.0, "kg"),
    "cda_m2": (0.1, 1.0, "m²"),
    "crr": (0.001, 0.03, ""),
    "drivetrain_efficiency": (0.8, 1.0, ""),
    "air_density_kg_m3": (0.8, 1.4, "kg/m³"),
    # the calibration's standard errors beside the fitted values (none for a value typed in)
    "cp_se_w": (0.0, 200.0, "W"),
    "awc_se_j": (0.0, 30000.0, "J"),
    "alpha_se_per_s": (0.0, 0.5, "1/s"),
    "recovery_a_se": (0.0, 1.0, ""),
    "recovery_b_se_w": (0.0, 300.0, "W"),
    # the rider's stated uncertainties on the day, for the finish band
    "cda_sd_pct": (0.0, 50.0, "%"),
    "mass_sd_kg": (0.0, 20.0, "kg"),
    "crr_sd_pct": (0.0, 100.0, "%"),
    # a ride's conditions and start state
    "wind_speed_mps": (0.0, 30.0, "m/s"),
    "wind_from_deg": (0.0, 360.0, "°"),
    "temperature_c": (-30.0, 50.0, "°C"),
    "trainer_resistance_n": (0.0, 200.0, "N"),
    "wheel_inertia_kg_m2": (0.0, 1.0, "kg·m²"),
    "v0_mps": (0.1, 30.0, "m/s"),
    "elapsed_s": (0.0, 86400.0, "s"),
    "power_w": (0.0, 2500.0, "W"),
    "max_power_w": (50.0, 2500.0, "W"),
    # the road's speed limits: a corner's grip and the spin-out speed (top gear, top cadence)
    "lateral_accel_mps2": (0.5, 12.0, "m/s²"),
    "spin_out_mps": (5.0, 40.0, "m/s"),
    # a course's cleaning: the Gaussian σ of the elevation smoothing (0: the profile as given)
    "smoothing_m": (0.0, 500.0, "m"),
    # a constrained plan (the finish reserve is checked against the athlete's AWC)
    "max_avg_power_w": (30.0, 2500.0, "W"),
    "target_time_s": (10.0, 172800.0, "s"),
    # a solve's grid (overrides of its preset)
    "step_m": (1.0, 5000.0, "m"),
    "v_nodes": (2.0, 2000.0, ""),
    "w_nodes": (2.0, 2000.0, ""),
    "u_nodes": (2.0, 2000.0, ""),
}


def range_text(name: str) -> str:
    """The allowed range of `name` as people write it: "0.1–1.0 m²", "50–700 W"."""
    low, high, unit = RANGES[name]
    mixed = low.is_integer() != high.is_integer()
    bounds = [f"{x:.1f}" if mixed and x.is_integer() else f"{x:g}" for x in (low, high)]
    return f"{bounds[0]}–{bounds[1]}" + (f" {unit}" if unit else "")


POUND_KG = 0.45359237
"""One international avoirdupois pound, kg."""
KPH_MPS = 1.0 / 3.6
MPH_MPS = 0.44704

# unit of a range -> the units people type instead, and the factor from them to it
UNIT_SLIPS: dict[str, tuple[tuple[str, float], ...]] = {
    "J": (("kJ", 1000.0),),
    "kg": (("lb", POUND_KG),),
    "m/s": (("km/h", KPH_MPS), ("mph", MPH_MPS)),
}


def number_text(value: float) -> str:
    """`value` as short as it reads back exactly: 0.14, 35, 1e-320 (not 9.99989e-321)."""
    exact = [text for text in (f"{value:g}", repr(float(value))) if float(text) == value]
    return min(exact, key=len) if exact else repr(float(value))


def _converted_text(value: float) -> str:
    """A converted value as people write it: 20000, 69.9, 22.2."""
    return f"{value:.0f}" if abs(value) >= 100 else f"{value:.1f}".removesuffix(".0")


def range_message(name: str, value: float) -> str:
    """A one-line refusal of `value` for field `name`, with a guess at the slip: another unit
    ("20 kJ = 20000 J?", "154 lb = 69.9 kg?", "80 km/h = 22.2 m/s?") when that puts it in the
    range, else a decimal point in the wrong place ("did you mean 0.32?")."""
    low, high, unit = RANGES[name]
    shown = number_text(value)
    message = f"{name} = {shown} is outside {range_text(name)}"
    for typed, factor in UNIT_SLIPS.get(unit, ()):
        if low <= value * factor <= high:
            return f"{message}; {shown} {typed} = {_converted_text(value * factor)} {unit}?"
    centre = math.sqrt(low * high) if low > 0 else high / 2
    guesses = [value / f for f in (10.0, 100.0, 1000.0, 0.1, 0.01, 0.001) if value > 0]
    guesses = [g for g in guesses if low <= g <= high]
    if guesses:
        best = min(guesses, key=lambda g: abs(math.log(g / centre)))
        return f"{message}; did you mean {best:g}?"
    return message


def check_range(name: str, value: float) -> float:
    """Return `value` if it lies in the range of `name`; raise InputError saying why not."""
    low, high, _ = RANGES[name]
    if not (isinstance(value, int | float) and math.isfinite(value) and low <= value <= high):
        raise InputError(range_message(name, float(value)))
    return float(value)


# ---------------------------------------------------------------- the rules of a solve
# One rule set, one message per rule: `pacinglab.solver.request.SolveRequest.validate` (the CLI
# and the API, before anything is queued) and `pacinglab.solver.solve` (a direct caller of the
# core) both check with these, so a value is refused in the same words wherever it comes in.


def is_number(value: object) -> bool:
    """A finite int or float, not a bool (JSON's true is not 1)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def check_field(name: str, value: object, *, below_hint: str = "") -> float:
    """`value` if it is a finite number inside the range of `name`; FieldError naming the
    field, the value and the range with its unit (`below_hint` added to a value below it)."""
    if not is_number(value):
        message = f"{name} = {value!r} is not a number; give {range_text(name)}"
        raise FieldError(message, loc=(name,))
    number = float(value)  # type: ignore[arg-type]
    low, high, _ = RANGES[name]
    if not low <= number <= high:
        hint = below_hint if number < low else ""
        raise FieldError(range_message(name, number) + hint, loc=(name,))
    return number


NODE_OPTIONS = ("v_nodes", "w_nodes", "u_nodes")
"""The grid's node counts, whole numbers in their ranges."""


def check_nodes(name: str, value: object) -> int:
    """A node count (`NODE_OPTIONS`): a whole number inside its range."""
    number = check_field(name, value)
    if number != int(number):
        raise FieldError(f"{name} = {number:g} is not a whole number of nodes", loc=(name,))
    return int(number)


def check_preset(preset: object, presets: Iterable[str]) -> str:
    """One of the solver's grids by name."""
    names = tuple(presets)
    if preset not in names:
        raise FieldError(f"preset = {preset!r} is not one of {', '.join(names)}", loc=("preset",))
    return str(preset)


STANDING_START_HINT = "; 0.1 m/s is a standing start"


def check_start_speed(v0_mps: object) -> float:
    """The speed at the start, m/s (`v0_mps`)."""
    return check_field("v0_mps", v0_mps, below_hint=STANDING_START_HINT)


def _check_tank(name: str, value: object, awc_j: float, what: str) -> float:
    """A W' balance `name` from 0 up to the athlete's AWC, refused naming `what` it is."""
    if not is_number(value) or not 0.0 <= float(value) <= awc_j:  # type: ignore[arg-type]
        shown = f"{value:g} J" if is_number(value) else repr(value)
        raise FieldError(
            f"{name} = {shown} is outside 0–{awc_j:g} J {what}; give the W' balance "
            f"{'at the start' if name == 'w0_j' else 'to keep at the finish'} in joules",
            loc=(name,),
        )
    return float(value)  # type: ignore[arg-type]


def check_start_energy(w0_j: object, awc_j: float) -> float:
    """The W' balance at the start, 0 up to the athlete's AWC (a full tank)."""
    return _check_tank("w0_j", w0_j, awc_j, "(0 up to the athlete's AWC, a full tank)")


def check_reserve(reserve_j: object, awc_j: float) -> float:
    """The W' balance to keep at the finish, 0 up to the athlete's AWC."""
    return _check_tank("reserve_j", reserve_j, awc_j, "(0 up to the athlete's AWC)")


def check_start_point(from_distance_m: object, start_m: float, end_m: float) -> float:
    """Where a re-plan starts: on the course, at least 1 m before its finish."""
    latest_m = end_m - 1.0
    value = from_distance_m
    if not is_number(value) or not start_m <= float(value) < latest_m:  # type: ignore[arg-type]
        shown = f"{value:g} m" if is_number(value) else repr(value)
        beyond = is_number(value) and float(value) >= latest_m  # type: ignore[arg-type]
        where = "beyond the end of" if beyond else "not on"
        raise FieldError(
            f"from_distance_m = {shown} is {where} the course ({end_m:.0f} m); a re-plan "
            f"starts at {start_m:g}–{latest_m:.0f} m",
            loc=("from_distance_m",),
        )
    return float(value)  # type: ignore[arg-type]
