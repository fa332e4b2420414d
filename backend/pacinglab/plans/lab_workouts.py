"""The lab tests that calibrate the models, as trainer workouts: the 3-minute all-out test, the
interval tests of the paper's Fig. 4, and a ramp test.

Every protocol is a list of timed steps (`ProtocolStep`) for one athlete, written by the same
writers as the pacing plans: a FIT workout (`duration_type = time`), ZWO, ERG and MRC. The
FIT workout is named in the 15 characters a head unit shows (`Protocol.head_unit_title`:
"3-min all-out", "Int 211W 6min" for the interval test recovering at 211 W for 6 min,
"Ramp 25W/min"), and so are its steps ("2 min at CP4", "recover 15 min", "ramp 375 W");
the other files carry the whole title.

**3MT** (`three_minute_test`; Vanhatalo, Doust & Burnley 2007, the paper's [59]): a warm-up of
`WARMUP_S` = 10 min, as in the paper's interval protocol, then `ALL_OUT_S` = 180 s all-out:
sprint from the first second and keep pushing as hard as possible to the end, never pacing.
CP is the mean power of the last 30 s and AWC the work above it (Section II-C).

**Interval test** (`interval_test`; Section IV, Fig. 4): the warm-up of 10 min, 2 min at CP4,
a recovery at one of three powers for one of three durations, then the 3MT (180 s all-out)
that spends what is left of AWC. The nine tests (three powers × three durations) are ridden on
nine visits at least 24 h apart. CP4 is "the power at which all of the subject's AWC will be
consumed in 4 minutes": by Eq. (1), P = CP + AWC/t_lim, that is

    CP4 = CP + AWC / 240 s,

which spends AWC/2 in the 2 min the paper states. The paper prints CP4 = AWC/240; that is only
the part above CP (for Table II subject 14, AWC/240 = 32.7 W, while CP + AWC/240 = 274.7 W).
The recovery powers are 80 W (the CompuTrainer's lowest), 0.9·P_GET and midway between P_GET
and CP, (P_GET + CP)/2; the durations 2, 6 and 15 min. P_GET is the power at the gas exchange
threshold of a ramp test (the athlete file's `p_get_w`); without it the interval tests are
refused.

**Ramp test** (`ramp_test`): the ramp to exhaustion that finds the gas exchange threshold (the
paper's test (i); Whipp, Davis, Torres & Wasserman 1981, J Appl Physiol 50:217–221, with the
V-slope method of Beaver, Wasserman & Whipp 1986, J Appl Physiol 60:2020–2027), as the common
step form every format carries: `RAMP_BASELINE_S` = 3 min at `RAMP_START_W` = 100 W, then
1-min steps rising by `RAMP_STEP_W` = 25 W (25 W/min, which takes most riders to exhaustion in
the 8–12 min that Buchfuhrer et al. 1983, J Appl Physiol 55:1558–1564, recommend), written up
to 1.6·CP (at least to 300 W), beyond any likely peak, then an open step "to exhaustion"
(FIT: duration and target `open`, ended with the lap button; ZWO: a `FreeRide` of
`RAMP_OPEN_ZWO_S`, Zwift giving every block a length) and the cool-down. ERG and MRC files
cannot leave a step open: they continue the 1-min steps up to `RAMP_TRAINER_CEILING_FRACTION_OF_CP`
= 2·CP (at least to 300 W), each cue saying "stop when you can no longer hold the target",
then the cool-down.

Not from the paper, and so stated here: the warm-up's power, `WARMUP_FRACTION_OF_CP` = 0.5·CP
(the paper gives its length only), and the cool-down of `COOLDOWN_S` = 5 min at 80 W after the
all-out efforts.

The all-out steps have no target: the FIT step's target is `open`, the ZWO step a `FreeRide`
(the trainer out of ERG mode). ERG and MRC files set the trainer's power every second, so they
cannot hold an all-out effort (the rider, not the trainer, sets its power): the 3MT and the
interval tests, which end in one, are refused in ERG and MRC (`protocol_file`), saying to take
FIT or ZWO or to ride the test in the trainer's level or slope mode. The resistance is that of
the 3MT's authors (Vanhatalo, Doust & Burnley 2007, Med Sci Sports Exerc 39:548–555, the
paper's [59]): the ergometer's linear mode, in which power = linear factor × cadence², with the
linear factor set so that the rider reaches 50 %Δ, halfway between the power at the gas
exchange threshold and the ramp's peak power, at their preferred cadence; 50 %Δ lies near CP
(Burnley, Doust & Vanhatalo 2006, the paper's [47]: end-test power 257 W between P_GET 169 W and
the ramp's end 368 W, whose 50 %Δ is 268.5 W). On a home trainer that is level or slope mode
in a gear that gives about CP at the preferred cadence; the all-out cue and the description
say so.

**Recovery that refills the tank.** By the recovery model, Eq. (2)–(4), a recovery at P below
CP refills the tank at CP − P_adj with P_adj = a·P + b (Eq. 10, `energy_rate_from_power_w`),
capped at AWC. The 2 min at CP4 spend D = AWC/2; a recovery of T_rec that refills
(CP − P_adj)·T_rec ≥ D less the analysis's floor of 1 % of AWC (`SATURATION_FLOOR_FRACTION_OF_AWC`)
fills the tank before it ends, and the test only says w_rec ≥ D: the analysis leaves it out of
the fit as saturated. With the athlete's a and b known, `interval_refill` computes this and the
interval test carries a warning with the figures (`Protocol.warnings`). Table II subject 14
(CP 242 W, AWC 7841 J, a 0.0772, b 222.5 W): at 80 W, P_adj = 228.68 W, 13.32 W below CP, so
15 min refill 11.99 kJ against D = 3.92 kJ; the tank is full after 294 s.

ZWO and MRC powers are fractions of the device's FTP: they are written with FTP = CP, and the
file's description says so.
"""

from __future__ import annotations

from dataclasses import dataclass

from pacinglab.errors import FieldError, InputError
from pacinglab.physiology.energy import energy_rate_from_power_w
from pacinglab.physiology.recovery import SATURATION_FLOOR_FRACTION_OF_AWC
from pacinglab.plans.formats import trainer_file_text, zwo_document
from pacinglab.plans.names import head_unit_name
from pacinglab.plans.segments import RANGE_FRACTION, RANGE_MIN_W

PROTOCOL_NAMES = ("3mt", "interval", "ramp")
PROTOCOL_FORMATS = ("fit", "zwo", "erg", "mrc")

WARMUP_S = 600.0
"""The warm-up before the interval test (Section IV), and before the 3MT here."""

WARMUP_FRACTION_OF_CP = 0.5
"""The warm-up's power, a fraction of CP (the paper gives only the warm-up's length)."""

ALL_OUT_S = 180.0
"""The 3-minute all-out effort (Section II-C, [59])."""

CP4_S = 120.0
"""The interval at CP4 that spends half of AWC (Section IV)."""

CP4_LIMIT_S = 240.0
"""CP4 spends the whole AWC in this time: CP4 = CP + AWC/240 (Eq. 1)."""

RECOVERY_FLOOR_W = 80.0
"""The lowest recovery power, the CompuTrainer's minimum (Section IV)."""

GET_RECOVERY_FRACTION = 0.9
"""The second recovery power is 0.9·P_GET (Section IV)."""

RECOVERY_POWERS = ("80w", "0.9get", "midway")
"""The interval tests' recovery powers: 80 W, 0.9·P_GET, midway between P_GET and CP."""

RECOVERY_MINUTES = (2, 6, 15)
"""The interval tests' recovery durations, min (Section IV)."""

COOLDOWN_S = 300.0
"""An easy spin after the all-out efforts (not part of the tests)."""

RAMP_BASELINE_S = 180.0
RAMP_START_W = 100.0
RAMP_STEP_S = 60.0
RAMP_STEP_W = 25.0
RAMP_CEILING_FRACTION_OF_CP = 1.6
"""The ramp's steps are written up to this fraction of CP, beyond any likely peak."""

RAMP_TRAINER_CEILING_FRACTION_OF_CP = 2.0
"""ERG and MRC, which cannot leave a step open, continue the ramp's steps up to 2·CP."""

RAMP_MIN_STEPS = 8
"""At least this many steps (to 300 W), whatever the CP."""

RAMP_OPEN_ZWO_S = 300.0
"""The length of the ramp's open step in a ZWO file (Zwift gives every block a length)."""

OPEN_FORMATS = ("fit", "zwo")
"""The formats with an open step: a FIT target and duration `open`, a ZWO `FreeRide`."""

TRAINER_FORMATS = ("erg", "mrc")
"""The formats that set the trainer's power at every moment (no open step)."""

P_GET_HINT = (
    "find the power at the gas exchange threshold with a ramp test with gas exchange "
    '(`pacinglab protocol ramp`), then add it to the athlete file as "p_get_w": W (or write '
    "a new one with `pacinglab athlete init … --p-get-w W`)"
)
"""How to get the missing P_GET; the web service names its own way where it differs."""

ALL_OUT_CUE = (
    "ALL OUT for 3 min: sprint from the first second and keep pushing as hard as you can to "
    "the end, do not pace yourself. Trainer in level or slope mode, not ERG, in a gear that "
    "gives about {cp_w:.0f} W (CP) at your preferred cadence"
)
"""The all-out step's cue, with the athlete's CP (module docstring: the 3MT's resistance)."""

RESISTANCE_NOTE = (
    "3MT resistance of [59] (Vanhatalo, Doust & Burnley 2007): linear mode, power = L x "
    "rpm^2, L set so that the preferred cadence gives 50 % of GET-to-peak power, near CP; at "
    "home, level or slope mode in a gear giving about {cp_w:.0f} W at that cadence."
)
"""The files' note on the all-out's resistance (module docstring)."""


@dataclass(frozen=True)
class ProtocolStep:
    """One step of a protocol: `duration_s` (None: open, until the rider ends it with the lap
    button) at `power_w` (None: all-out, no target), with its `name`, the `cue` for the rider
    and its FIT `intensity` (warmup, active, recovery, cooldown)."""

    duration_s: float | None
    power_w: float | None
    name: str
    cue: str
    intensity: str

    @property
    def power_low_w(self) -> float | None:
        return None if self.power_w is None else max(0.0, self.power_w - self._spread_w)

    @property
    def power_high_w(self) -> float | None:
        return None if self.power_w is None else self.power_w + self._spread_w

    @property
    def _spread_w(self) -> float:
        return max(RANGE_MIN_W, RANGE_FRACTION * (self.power_w or 0.0))


@dataclass(frozen=True)
class Protocol:
    """A test protocol for one athlete: `name` (3mt, interval, ramp), a `title` that says what
    it is and its `head_unit_title` in the 15 characters a head unit shows (the FIT workout's
    name: "3-min all-out", "Int 211W 6min", "Ramp 25W/min"), the athlete's CP (the trainer
    files' FTP), the steps of the formats with an open step (FIT, ZWO) and what to know about
    it. `trainer_steps` are the steps of the ERG and MRC files, every one with a power, or
    None where the protocol cannot be ridden in ERG (an all-out step). `warnings` say where
    the test, as asked for, cannot measure what it is for (`interval_refill`); `notes` what
    else the files' descriptions say first."""

    name: str
    title: str
    head_unit_title: str
    critical_power_w: float
    steps: tuple[ProtocolStep, ...]
    about: str
    trainer_steps: tuple[ProtocolStep, ...] | None = None
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def steps_for(self, fmt: str) -> tuple[ProtocolStep, ...]:
        """The steps written in format `fmt`: `trainer_steps` for ERG and MRC, else `steps`."""
        if fmt in TRAINER_FORMATS and self.trainer_steps is not None:
            return self.trainer_steps
        return self.steps

    def total_s_for(self, fmt: str) -> float:
        """The timed steps' seconds in format `fmt` (an open step counts 0 s)."""
        return sum(step.duration_s or 0.0 for step in self.steps_for(fmt))

    @property
    def total_s(self) -> float:
        return self.total_s_for("fit")

    def description(self, fmt: str = "fit") -> str:
        """The files' description: how long the test is, its warnings and notes first, then
        the FTP the percentages refer to and what to know. A FIT workout, whose strings hold
        254 bytes, has its `head_unit_title` in `wkt_name` and watts for targets: its
        description is the length, the warnings and the notes."""
        opens = any(step.duration_s is None for step in self.steps_for(fmt))
        length = f"{self.total_s_for(fmt) / 60:.1f} min{' and to exhaustion' if opens else ''}"
        first = " ".join((f"{length}.", *self.warnings, *self.notes))
        if fmt == "fit":
            return first
        return (
            f"{self.title}: {first} FTP = CP = {self.critical_power_w:.0f} W: set your "
            "device's FTP to your critical power so that the percentages are the watts. "
            f"{self.about}"
        )


def _checked(cp_w: float, awc_j: float) -> None:
    if not cp_w > 0 or not awc_j > 0:
        raise InputError(f"a protocol needs CP and AWC above 0; got CP {cp_w} W, AWC {awc_j} J")


def _steady(duration_s: float, power_w: float, name: str, cue: str, intensity: str) -> ProtocolStep:
    return ProtocolStep(duration_s, power_w, name, cue, intensity)


def _warmup(cp_w: float) -> ProtocolStep:
    power = WARMUP_FRACTION_OF_CP * cp_w
    return _steady(WARMUP_S, power, "warm-up", f"warm up, easy: {power:.0f} W for 10 min", "warmup")


def _all_out(cp_w: float) -> ProtocolStep:
    return ProtocolStep(ALL_OUT_S, None, "3 min all out", ALL_OUT_CUE.format(cp_w=cp_w), "active")


def _cooldown() -> ProtocolStep:
    return _steady(
        COOLDOWN_S,
        RECOVERY_FLOOR_W,
        "cool-down",
        f"cool down: spin easy at {RECOVERY_FLOOR_W:.0f} W",
        "cooldown",
    )


def three_minute_test(*, cp_w: float, awc_j: float) -> Protocol:
    """The 3MT (module docstring): 10 min warm-up, 180 s all-out, cool-down."""
    _checked(cp_w, awc_j)
    return Protocol(
        name="3mt",
        title="3-minute all-out test",
        head_unit_title="3-min all-out",
        critical_power_w=cp_w,
        steps=(_warmup(cp_w), _all_out(cp_w), _cooldown()),
        about="CP is the mean power of the last 30 s, AWC the work above CP.",
        notes=(RESISTANCE_NOTE.format(cp_w=cp_w),),
    )


def recovery_power_w(recovery: str, *, cp_w: float, p_get_w: float | None) -> float:
    """The recovery power of an interval test: 80 W, 0.9·P_GET or (P_GET + CP)/2. FieldError
    at `recovery` for another name, and for 0.9get or midway without `p_get_w`."""
    if recovery not in RECOVERY_POWERS:
        raise FieldError(
            f"recovery {recovery!r} is not one of the interval tests' recovery powers: "
            f"{', '.join(RECOVERY_POWERS)} (80 W, 0.9·P_GET, midway between P_GET and CP)",
            loc=("recovery",),
        )
    if recovery == "80w":
        return RECOVERY_FLOOR_W
    if p_get_w is None:
        raise FieldError(
            f"recovery {recovery} needs the athlete's P_GET; {P_GET_HINT}", loc=("p_get_w",)
        )
    if recovery == "0.9get":
        return GET_RECOVERY_FRACTION * p_get_w
    return 0.5 * (p_get_w + cp_w)


def cp4_w(cp_w: float, awc_j: float) -> float:
    """CP4 = CP + AWC/240 s, the power that spends the whole AWC in 4 min (Eq. 1; the paper
    prints AWC/240, the part above CP: module docstring)."""
    return cp_w + awc_j / CP4_LIMIT_S


@dataclass(frozen=True)
class RecoveryRefill:
    """What an interval test's recovery refills on the athlete's recovery model (Eq. 2–4):
    the recovery at `recovery_power_w` for `recovery_s`, the adjusted power P_adj = a·P + b,
    the refill rate CP − P_adj (W, J/s), the energy it would refill uncapped and the deficit D
    = AWC/2 left by the 2 min at CP4 (J), the seconds until the tank is full (None when it
    never fills) and whether the test is saturated: the refill reaches D less 1 % of AWC."""

    recovery_power_w: float
    recovery_s: float
    adjusted_power_w: float
    rate_w: float
    refill_j: float
    deficit_j: float
    full_after_s: float | None
    saturated: bool

    def warning(self) -> str:
        """The warning of a saturated recovery, with its figures (ASCII only: it is sent in
        an HTTP header)."""
        return (
            f"on the athlete's recovery model (P_adj = a*P + b = {self.adjusted_power_w:.1f} W, "
            f"{self.rate_w:.1f} W below CP) this recovery refills {self.refill_j / 1000:.1f} kJ "
            f"against the {self.deficit_j / 1000:.1f} kJ spent at CP4, full after "
            f"{(self.full_after_s or 0.0) / 60:.1f} min: the test cannot tell the recovery "
            "apart: ride it shorter or harder."
        )


def interval_refill(
    *,
    cp_w: float,
    awc_j: float,
    recovery_power_w: float,
    recovery_s: float,
    recovery_a: float,
    recovery_b_w: float,
) -> RecoveryRefill:
    """The refill of an interval test's recovery on the model P_adj = a·P + b (module
    docstring): rate CP − P_adj from Eq. (10) (`energy_rate_from_power_w`), refill = rate ×
    T_rec, D = (CP4 − CP) × 120 s = AWC/2, saturated when the refill ≥ D − 1 % of AWC."""
    rate_w = energy_rate_from_power_w(recovery_power_w, cp_w, recovery_a, recovery_b_w)
    deficit_j = (cp4_w(cp_w, awc_j) - cp_w) * CP4_S
    refill_j = rate_w * recovery_s
    return RecoveryRefill(
        recovery_power_w=recovery_power_w,
        recovery_s=recovery_s,
        adjusted_power_w=recovery_a * recovery_power_w + recovery_b_w,
        rate_w=rate_w,
        refill_j=refill_j,
        deficit_j=deficit_j,
        full_after_s=deficit_j / rate_w if rate_w > 0 else None,
        saturated=refill_j >= deficit_j - SATURATION_FLOOR_FRACTION_OF_AWC * awc_j,
    )


def interval_test(
    *,
    cp_w: float,
    awc_j: float,
    p_get_w: float | None,
    recovery: str = "80w",
    recovery_min: int = 2,
    p_get_hint: str = P_GET_HINT,
    recovery_a: float | None = None,
    recovery_b_w: float | None = None,
) -> Protocol:
    """One interval test of Fig. 4 (module docstring): 10 min warm-up, 2 min at CP4, the
    recovery at `recovery` (80w, 0.9get, midway) for `recovery_min` (2, 6, 15) minutes, 180 s
    all-out, cool-down. 80w needs no P_GET; 0.9get and midway are refused without `p_get_w`
    (FieldError at `p_get_w`, saying how to get it: `p_get_hint`, in the caller's terms). A
    `p_get_w`, `recovery` or `recovery_min` it cannot take is refused, naming its input. With
    the athlete's `recovery_a` and `recovery_b_w`, a recovery that refills the tank
    (`interval_refill`) is a warning of the protocol."""
    _checked(cp_w, awc_j)
    if isinstance(recovery_min, bool) or recovery_min not in RECOVERY_MINUTES:
        raise FieldError(
            f"recovery_min {recovery_min!r} is not one of the interval tests' recovery "
            f"durations: {', '.join(str(m) for m in RECOVERY_MINUTES)} min",
            loc=("recovery_min",),
        )
    if p_get_w is not None and not 0 < p_get_w < cp_w:
        raise FieldError(
            f"p_get_w = {p_get_w:g} W is not below cp_w = {cp_w:g} W; the gas exchange "
            "threshold lies below critical power: check both values",
            loc=("p_get_w",),
        )
    if recovery in RECOVERY_POWERS[1:] and p_get_w is None:
        raise FieldError(
            f"the interval tests recovering at 0.9·P_GET (0.9get) and midway between P_GET and "
            f"CP (midway) need the athlete's P_GET; {p_get_hint}; the 80 W recovery (80w) "
            "needs none",
            loc=("p_get_w",),
        )
    rest_w = recovery_power_w(recovery, cp_w=cp_w, p_get_w=p_get_w)
    high_w = cp4_w(cp_w, awc_j)
    rest_cue = f"recover at {rest_w:.0f} W for {recovery_min} min"
    warnings: tuple[str, ...] = ()
    if recovery_a is not None and recovery_b_w is not None:
        refill = interval_refill(
            cp_w=cp_w,
            awc_j=awc_j,
            recovery_power_w=rest_w,
            recovery_s=60.0 * recovery_min,
            recovery_a=recovery_a,
            recovery_b_w=recovery_b_w,
        )
        if refill.saturated:
            warnings = (f"Warning: {refill.warning()}",)
            rest_cue += (
                f". Warning: refills {refill.refill_j / 1000:.1f} kJ against "
                f"{refill.deficit_j / 1000:.1f} kJ spent, full after "
                f"{(refill.full_after_s or 0.0) / 60:.1f} min: this test cannot tell the "
                "recovery apart"
            )
    steps = (
        _warmup(cp_w),
        _steady(
            CP4_S,
            high_w,
            "2 min at CP4",
            f"hold {high_w:.0f} W (CP4) for 2 min: half your AWC",
            "active",
        ),
        _steady(60.0 * recovery_min, rest_w, f"recover {recovery_min} min", rest_cue, "recovery"),
        _all_out(cp_w),
        _cooldown(),
    )
    return Protocol(
        name="interval",
        title=f"Interval test: recovery at {rest_w:.0f} W for {recovery_min} min",
        head_unit_title=f"Int {rest_w:.0f}W {recovery_min}min",
        critical_power_w=cp_w,
        steps=steps,
        about=(
            f"CP4 = CP + AWC/240 = {high_w:.0f} W spends half of AWC in 2 min; the 3 min "
            "all-out spends what is left. One of nine tests: recovery at 80 W, 0.9·P_GET and "
            "midway between P_GET and CP for 2, 6 and 15 min, at least 24 h apart."
        ),
        warnings=warnings,
        notes=(RESISTANCE_NOTE.format(cp_w=cp_w),),
    )


def _ramp_steps(cp_w: float, ceiling_fraction: float, cue: str) -> list[ProtocolStep]:
    """The baseline and the 1-min steps of +25 W up to `ceiling_fraction`·CP (at least 8)."""
    steps = [
        _steady(
            RAMP_BASELINE_S,
            RAMP_START_W,
            "baseline",
            f"spin at {RAMP_START_W:.0f} W for 3 min",
            "warmup",
        ),
    ]
    power = RAMP_START_W + RAMP_STEP_W
    ceiling_w = max(ceiling_fraction * cp_w, RAMP_START_W + RAMP_MIN_STEPS * RAMP_STEP_W)
    while power <= ceiling_w:
        steps.append(
            _steady(RAMP_STEP_S, power, f"ramp {power:.0f} W", cue.format(power=power), "active")
        )
        power += RAMP_STEP_W
    return steps


def ramp_test(*, cp_w: float) -> Protocol:
    """The ramp test (module docstring): 3 min at 100 W, then 1-min steps of +25 W up to
    1.6·CP and an open step to exhaustion (FIT, ZWO), or up to 2·CP (ERG, MRC); a cool-down."""
    if not cp_w > 0:
        raise InputError(f"a ramp test is written up to 1.6·CP; CP is {cp_w} W")
    to_exhaustion = ProtocolStep(
        None,
        None,
        "to exhaustion",
        "to exhaustion: keep pushing harder than the last step until you cannot go on, then "
        "press lap for the cool-down",
        "active",
    )
    open_steps = _ramp_steps(
        cp_w, RAMP_CEILING_FRACTION_OF_CP, "{power:.0f} W: keep going until you cannot hold it"
    )
    trainer_steps = _ramp_steps(
        cp_w,
        RAMP_TRAINER_CEILING_FRACTION_OF_CP,
        "{power:.0f} W: stop when you can no longer hold the target",
    )
    return Protocol(
        name="ramp",
        title="Ramp test, 25 W per minute",
        head_unit_title="Ramp 25W/min",
        critical_power_w=cp_w,
        steps=(*open_steps, to_exhaustion, _cooldown()),
        about=(
            "Ride to exhaustion; with gas exchange recorded, P_GET is the power at the gas "
            "exchange threshold (V-slope)."
        ),
        trainer_steps=(*trainer_steps, _cooldown()),
    )


def protocol_for(
    name: str,
    *,
    cp_w: float,
    awc_j: float,
    p_get_w: float | None = None,
    recovery: str = "80w",
    recovery_min: int = 2,
    p_get_hint: str = P_GET_HINT,
    recovery_a: float | None = None,
    recovery_b_w: float | None = None,
) -> Protocol:
    """The protocol `name` (3mt, interval, ramp) for an athlete; FieldError for another name,
    or an input the protocol cannot take (`interval_test`)."""
    if name == "3mt":
        return three_minute_test(cp_w=cp_w, awc_j=awc_j)
    if name == "interval":
        return interval_test(
            cp_w=cp_w,
            awc_j=awc_j,
            p_get_w=p_get_w,
            recovery=recovery,
            recovery_min=recovery_min,
            p_get_hint=p_get_hint,
            recovery_a=recovery_a,
            recovery_b_w=recovery_b_w,
        )
    if name == "ramp":
        return ramp_test(cp_w=cp_w)
    raise FieldError(
        f"no protocol {name!r}; the protocols are {', '.join(PROTOCOL_NAMES)}", loc=("name",)
    )


def _starts_s(steps: tuple[ProtocolStep, ...]) -> list[float]:
    starts, clock = [], 0.0
    for step in steps:
        starts.append(clock)
        clock += step.duration_s or 0.0
    return [*starts, clock]


def trainer_refusal(protocol: Protocol, fmt: str) -> str:
    """Why `protocol` cannot be an ERG or MRC file (it holds an all-out step), and what to do."""
    warmup_w = WARMUP_FRACTION_OF_CP * protocol.critical_power_w
    return (
        f"the {protocol.name} protocol cannot be written as {fmt}: ERG and MRC files set the "
        "trainer's power, and a 3-minute all-out effort has no power to set (the rider sets "
        "it); ask for the fit or zwo format, whose all-out step is open, or ride it without a "
        "file in the trainer's level or slope mode: after the steps before it (the warm-up at "
        f"{warmup_w:.0f} W), sprint all out for 3 min in a gear that gives about "
        f"{protocol.critical_power_w:.0f} W (CP) at your preferred cadence, like the linear "
        "mode of the 3MT's authors (Vanhatalo, Doust & Burnley 2007)"
    )


def _trainer_steps(protocol: Protocol, fmt: str) -> tuple[ProtocolStep, ...]:
    steps = protocol.steps_for(fmt)
    if any(step.power_w is None or step.duration_s is None for step in steps):
        raise FieldError(trainer_refusal(protocol, fmt), loc=("format",))
    return steps


def protocol_erg_text(protocol: Protocol) -> str:
    """The ERG file: minutes and watts, two rows per step; the cues in [COURSE TEXT].
    FieldError at `format` for a protocol with an all-out step (`trainer_refusal`)."""
    steps = _trainer_steps(protocol, "erg")
    return _trainer(protocol, "erg", "WATTS", [s.power_w or 0.0 for s in steps], ".1f")


def protocol_mrc_text(protocol: Protocol) -> str:
    """The MRC file: minutes and percent of FTP = CP; refused as `protocol_erg_text` is."""
    steps = _trainer_steps(protocol, "mrc")
    cp = protocol.critical_power_w
    return _trainer(
        protocol, "mrc", "PERCENT", [100.0 * (s.power_w or 0.0) / cp for s in steps], ".2f"
    )


def _trainer(protocol: Protocol, fmt: str, units: str, values: list[float], spec: str) -> str:
    steps = protocol.steps_for(fmt)
    starts = _starts_s(steps)
    rows = []
    for j, value in enumerate(values):
        rows += [(starts[j] / 60.0, value), (starts[j + 1] / 60.0, value)]
    texts = [
        (starts[j], step.cue, min(10.0, step.duration_s or 0.0)) for j, step in enumerate(steps)
    ]
    return trainer_file_text(
        name=protocol.title,
        description_text=protocol.description(fmt),
        ftp_w=protocol.critical_power_w,
        units=units,
        rows=rows,
        texts=texts,
        spec=spec,
    )


def protocol_zwo_text(protocol: Protocol) -> str:
    """The Zwift workout: a SteadyState per step (fraction of FTP = CP), a FreeRide for an
    all-out or open step (an open one `RAMP_OPEN_ZWO_S` long), each cue as a text event."""
    cp = protocol.critical_power_w
    steps = [
        (
            RAMP_OPEN_ZWO_S if step.duration_s is None else step.duration_s,
            None if step.power_w is None else step.power_w / cp,
            step.cue,
        )
        for step in protocol.steps
    ]
    return zwo_document(
        name=protocol.title, description_text=protocol.description("zwo"), steps=steps
    )


def protocol_fit_bytes(protocol: Protocol) -> bytes:
    """The FIT workout: one `duration_type = time` step per protocol step (milliseconds on the
    wire), or `open` (ended with the lap button) for an open step; a power range in watts +
    1000, or an `open` target for an all-out step."""
    from pacinglab.plans.fit import fit_workout_file, power_range_target

    steps = []
    for step in protocol.steps:
        if step.power_w is None:
            target = {"target_type": "open", "target_value": 0}
        else:
            target = power_range_target(step.power_low_w or 0.0, step.power_high_w or 0.0)
        if step.duration_s is None:
            duration = {"duration_type": "open", "duration_value": 0}
        else:
            duration = {"duration_type": "time", "duration_value": round(1000.0 * step.duration_s)}
        steps.append(
            {
                "wkt_step_name": step.name,
                **duration,
                **target,
                "intensity": step.intensity,
                "notes": step.cue,
            }
        )
    return fit_workout_file(
        name=head_unit_name(protocol.head_unit_title),
        description_text=protocol.description("fit"),
        steps=steps,
    )


PROTOCOL_MEDIA = {
    "fit": ("application/vnd.ant.fit", "fit"),
    "zwo": ("application/xml", "zwo"),
    "erg": ("text/plain", "erg"),
    "mrc": ("text/plain", "mrc"),
}
"""Each protocol format's media type and file extension."""


def protocol_file(protocol: Protocol, fmt: str) -> str | bytes:
    """`protocol` in the format `fmt` (fit, zwo, erg, mrc). FieldError at `format` for another
    format, and for ERG or MRC of a protocol with an all-out step (`trainer_refusal`)."""
    writers = {
        "fit": protocol_fit_bytes,
        "zwo": protocol_zwo_text,
        "erg": protocol_erg_text,
        "mrc": protocol_mrc_text,
    }
    if fmt not in writers:
        raise FieldError(
            f"no protocol format {fmt!r}; the formats are {', '.join(PROTOCOL_FORMATS)}",
            loc=("format",),
        )
    return writers[fmt](protocol)
