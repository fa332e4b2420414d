"""The athlete file (`athlete.json`): the exchange format of every command and of the API.

`parse_athlete` validates it into a frozen `AthleteProfile` (plain Python: the solver uses it,
and the core imports nothing of the web). Each number has a range and a unit; a value outside
it is refused by name ("cda_m2 = 3.2 is outside 0.1–1.0 m²; did you mean 0.32?").

Physiology (the paper's Table II and Eq. 3–5): `cp_w` critical power, `awc_j` anaerobic work
capacity, `alpha_per_s` the slope of the max-power model Pmax = alpha·w + CP (Eq. 5),
`recovery_a` and `recovery_b_w` the recovery model P_adj = a·P + b (Eq. 4). The calibration
parameters alpha, a and b may be null until a 3MT or interval tests have been fitted. Beside a
fitted value its standard error (`cp_se_w`, `awc_se_j`, `alpha_se_per_s`, `recovery_a_se`,
`recovery_b_se_w`; null for a value typed in) gives the solve's finish band.
`p_get_w`, the power at the gas exchange threshold of a ramp test with gas exchange (Section
IV), is optional: the interval tests' recovery powers are 0.9·P_GET and midway between P_GET
and CP (`pacinglab.plans.lab_workouts`).

Ride physics (Eq. 9): rider and bike mass, drag area, rolling resistance, drivetrain efficiency
(1.0 as in the paper, which equates the pedal power with the power at the wheel) and air density
(1.225 kg/m³, sea level at 15 °C, the paper's constant ρ).
"""

from __future__ import annotations

import difflib
import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from pacinglab.errors import FieldError, InputError
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.ranges import RANGES, range_message
from pacinglab.text import clean_name, write_atomically

CALIBRATION_HINT = "fit a 3MT with `pacinglab fit 3mt FILE`"
"""How to get a missing cp_w or awc_j with the command line; the web service gives its own."""


class _KeyProblem(ValueError):
    """A refusal of one key of the athlete file; `key` names it (for `FieldError.loc`)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(message)
        self.key = key


@dataclass(frozen=True, kw_only=True)
class AthleteProfile:
    """A validated athlete file (`parse_athlete` checks one; made directly, nothing is
    checked). Unknown keys are refused, so a typo cannot pass silently."""

    name: str | None = None
    cp_w: float
    awc_j: float
    alpha_per_s: float | None = None
    recovery_a: float | None = None
    recovery_b_w: float | None = None
    p_get_w: float | None = None
    mass_kg: float = 70.0
    bike_mass_kg: float = 8.0
    cda_m2: float = 0.32
    crr: float = 0.004
    drivetrain_efficiency: float = 1.0
    air_density_kg_m3: float = 1.225
    cp_se_w: float | None = None
    awc_se_j: float | None = None
    alpha_se_per_s: float | None = None
    recovery_a_se: float | None = None
    recovery_b_se_w: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The athlete file's keys and values, in its order (what is stored and saved)."""
        return {key: getattr(self, key) for key in ATHLETE_KEYS}


ATHLETE_KEYS: tuple[str, ...] = tuple(field.name for field in fields(AthleteProfile))
"""The keys of the athlete file, in its order: name, cp_w, awc_j, ..."""


def _checked(data: Any, calibration_hint: str) -> dict[str, Any]:
    """The values of athlete document `data`, numbers as floats and the name as it is stored
    and shown (`pacinglab.text.clean_name`; none when only invisible characters were given);
    `_KeyProblem` naming the first bad key, ValueError for a document that is not an object."""
    if not isinstance(data, dict):
        raise ValueError("the athlete file must be a JSON object of keys such as cp_w, awc_j")
    for key in data:
        if key not in ATHLETE_KEYS:
            close = difflib.get_close_matches(str(key), ATHLETE_KEYS, n=1)
            hint = f"; did you mean {close[0]}?" if close else ""
            raise _KeyProblem(
                str(key), f"unknown key {key!r}{hint} (known keys: {', '.join(ATHLETE_KEYS)})"
            )
    for key in ("cp_w", "awc_j"):
        if data.get(key) is None:
            raise _KeyProblem(key, f"{key} is missing; {calibration_hint}")
    values = dict(data)
    for key, value in data.items():
        if key == "name" or value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise _KeyProblem(key, f"{key} = {value!r} is not a number")
        if value != value or not (RANGES[key][0] <= value <= RANGES[key][1]):
            raise _KeyProblem(key, range_message(key, _as_float(value)))
        values[key] = float(value)
    a, b = data.get("recovery_a"), data.get("recovery_b_w")
    if (a is None) != (b is None):
        raise _KeyProblem(
            "recovery_b_w" if b is None else "recovery_a",
            "recovery_a and recovery_b_w come together: give both or neither",
        )
    if b is not None and b >= data["cp_w"]:
        raise _KeyProblem(
            "recovery_b_w",
            f"recovery_b_w = {b:g} W is not below cp_w = {data['cp_w']:g} W: the athlete "
            "could never recover, even at 0 W (Eq. 4; Table II has b ≈ 0.8–0.9·CP)",
        )
    p_get = data.get("p_get_w")
    if p_get is not None and p_get >= data["cp_w"]:
        raise _KeyProblem(
            "p_get_w",
            f"p_get_w = {p_get:g} W is not below cp_w = {data['cp_w']:g} W: the gas exchange "
            "threshold lies below critical power; check both values",
        )
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise _KeyProblem("name", f"name = {name!r} is not text")
    values["name"] = (clean_name(name) or None) if name is not None else None
    return values


def rider_of(profile: AthleteProfile, *, air_density_kg_m3: float | None = None) -> Rider:
    """The rider and bike of Eq. (9): total mass = rider + bike."""
    return Rider(
        total_mass_kg=profile.mass_kg + profile.bike_mass_kg,
        cda_m2=profile.cda_m2,
        crr=profile.crr,
        drivetrain_efficiency=profile.drivetrain_efficiency,
        air_density_kg_m3=air_density_kg_m3 or profile.air_density_kg_m3,
    )


def physiology_of(profile: AthleteProfile, *, max_power_w: float | None = None) -> Physiology:
    """The energy balance and power limit of Eq. (5) and (10)."""
    return Physiology(
        cp_w=profile.cp_w,
        awc_j=profile.awc_j,
        alpha_per_s=profile.alpha_per_s,
        recovery_a=profile.recovery_a,
        recovery_b_w=profile.recovery_b_w,
        max_power_w=max_power_w,
    )


ATHLETE_NUMBERS: tuple[str, ...] = tuple(key for key in ATHLETE_KEYS if key != "name")
"""The numeric keys of the athlete file, each with a range in `pacinglab.ranges.RANGES`."""

STANDARD_ERRORS: dict[str, str] = {
    "cp_w": "cp_se_w",
    "awc_j": "awc_se_j",
    "alpha_per_s": "alpha_se_per_s",
    "recovery_a": "recovery_a_se",
    "recovery_b_w": "recovery_b_se_w",
}
"""The fitted values and the key of each one's standard error, stored beside it by the fit
that set it (the 3MT: CP, AWC, alpha; the interval tests: a, b) and cleared when the value is
typed in (`pacinglab.athletes.service.set_parameters`); the finish band reads them
(`pacinglab.solver.uncertainty`)."""

MODEL_NUMBERS: tuple[str, ...] = tuple(
    key for key in ATHLETE_NUMBERS if key not in STANDARD_ERRORS.values()
)
"""The athlete file's numbers the models use (not the standard errors)."""


def parse_athlete(
    data: Any, *, source: str = "athlete file", calibration_hint: str = CALIBRATION_HINT
) -> AthleteProfile:
    """Validate a decoded athlete document; raise InputError naming the first bad field, a
    `FieldError` whose `loc` is that key (`("cp_w",)`) when the problem is one key's.

    `calibration_hint` says how to get a missing cp_w or awc_j, in the caller's terms.
    """
    try:
        return AthleteProfile(**_checked(data, calibration_hint))
    except _KeyProblem as problem:
        raise FieldError(f"{source}: {problem}", loc=(problem.key,)) from None
    except ValueError as error:
        raise InputError(f"{source}: {error}") from None


def load_athlete(path: str | Path) -> AthleteProfile:
    """Read and validate `athlete.json`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file; create it with `pacinglab athlete init`") from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot read it as a UTF-8 text file ({error})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            f"{path}: not valid JSON ({error.msg} at line {error.lineno} column {error.colno})"
        ) from None
    return parse_athlete(data, source=str(path))


def save_athlete(profile: AthleteProfile, path: str | Path) -> None:
    """Write the athlete file atomically: a crash never leaves a half-written file."""
    write_atomically(path, json.dumps(profile.to_dict(), indent=2) + "\n")


def merged_profile(current: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """`current` with `values` merged in: a fitted value (`STANDARD_ERRORS`) changed without its
    standard error is one typed in, and loses the error stored beside the old value."""
    merged = {**current, **values}
    for key, se_key in STANDARD_ERRORS.items():
        if key in values and se_key not in values and values[key] != current.get(key):
            merged[se_key] = None
    return merged


def update_athlete(path: str | Path, **values: float | None) -> AthleteProfile:
    """Merge fitted values (with their standard errors) into the athlete file at `path`
    (created when absent) and save it (`merged_profile`)."""
    path = Path(path)
    current: dict[str, Any] = load_athlete(path).to_dict() if path.exists() else {}
    profile = parse_athlete(merged_profile(current, values), source=str(path))
    save_athlete(profile, path)
    return profile


def _as_float(value: int | float) -> float:
    """`value` as a float for a message; an integer too large for one (10^400 in a JSON body)
    is infinite."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf
