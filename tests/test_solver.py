"""The pacing solver against analytic answers, an independent NLP reference and invariants."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from pacinglab.errors import InputError
from pacinglab.physics.course import Course
from pacinglab.physics.parameters import Physiology, Rider
from pacinglab.physics.simulate import constant_power_plan, simulate
from pacinglab.solver.solve import PRESETS, prepare, solve

from support.solver_reference import ShootingReference
from support.subjects import RIDER, SUB_14, TABLE_II

SECTION_M = 25.0


def course_from_grades(grade: np.ndarray, name: str = "") -> Course:
    """A course of 25 m sections with the given grades."""
    distance = np.arange(grade.size + 1) * SECTION_M
    return Course(
        distance_m=distance, elevation_m=np.r_[0.0, np.cumsum(grade * SECTION_M)], name=name
    )


def generated_course(kind: str, length_m: float = 2500.0) -> Course:
    """Short generated courses of the five kinds the solver must handle."""
    s = (np.arange(round(length_m / SECTION_M)) + 0.5) * SECTION_M
    grade = {
        "flat": 0.0 * s,
        "hilly": 0.04 * np.sin(2 * np.pi * s / 1250.0),
        "rolling": 0.02 * np.sin(2 * np.pi * s / 600.0) + 0.01 * np.sin(2 * np.pi * s / 170.0),
        "steep": np.where((s // 500) % 2 == 0, 0.10, -0.03),
        "descent": np.where(s < 0.6 * length_m, -0.06, 0.03),
    }[kind]
    return course_from_grades(grade, kind)


def random_course(seed: int, length_m: float = 2000.0) -> Course:
    """A random smooth profile: a random walk in grade, clipped to ±12 %."""
    rng = np.random.default_rng(seed)
    steps = round(length_m / SECTION_M)
    grade = np.clip(np.cumsum(rng.normal(0.0, 0.006, steps)), -0.12, 0.12)
    return course_from_grades(grade, f"random {seed}")


# ---------------------------------------------------------------- analytic answer


def test_flat_without_anaerobic_capacity_rides_cp_and_matches_constant_cp() -> None:
    # With AWC = 1 J the limit is CP + alpha·w ≤ CP + 0.05 W: the only admissible plans ride at
    # most CP, and on the flat the fastest is CP throughout (time falls with power). So every
    # step is at CP to within the limit's 0.05 W, and the finish time equals the simulator's at
    # constant CP to within the DP's own accuracy (RK4 at ≤ 25 m sub-steps and the interpolation
    # in v, both well below 0.05 %).
    athlete = Physiology(cp_w=242.0, awc_j=1.0, alpha_per_s=0.0441)
    course = generated_course("flat", 3000.0)
    solution = solve(course, RIDER, athlete)
    assert np.all(np.abs(solution.power_w - 242.0) < 0.1)
    constant = simulate(course, RIDER, athlete, constant_power_plan(course, 242.0))
    assert solution.total_time_s == pytest.approx(constant.total_time_s, rel=5e-4)
    # 1 J above CP buys at most ~1e-5 of the time.
    assert solution.total_time_s >= constant.total_time_s * (1 - 1e-5)


# ---------------------------------------------------------------- the independent reference

KINDS = ("flat", "hilly", "rolling", "steep", "descent")


@pytest.fixture(scope="module")
def reference_gaps() -> dict[str, dict[str, float]]:
    """Per course kind: each preset's finish time relative to the NLP reference, in %."""
    gaps: dict[str, dict[str, float]] = {}
    for kind in KINDS:
        course = generated_course(kind)
        solutions = {name: solve(course, RIDER, SUB_14, preset=name) for name in PRESETS}
        reference = ShootingReference(course, RIDER, SUB_14, step_m=50.0)
        starts = [
            reference.resample(solutions[name].distance_m, solutions[name].power_w)
            for name in ("fine", "default")
        ]
        best_s, _ = reference.reference_time_s(starts, iterations=60)
        gaps[kind] = {
            name: 100.0 * (solution.total_time_s / best_s - 1.0)
            for name, solution in solutions.items()
        }
        gaps[kind]["reference_s"] = best_s
    return gaps


@pytest.mark.parametrize("kind", KINDS)
def test_presets_are_close_to_the_nlp_reference(kind: str, reference_gaps) -> None:
    # The reference optimises 50 powers per 2.5 km by SLSQP on a 5 m RK4 integration, started
    # from the `fine` and the `default` plans, and keeps the best replayed plan (a start counts
    # too), so it is at least as good as `fine`; the targets are 0.3 % for `default` and 0.1 %
    # for `fine`; the paper's grid (nearest node, Euler, v ≤ 16 m/s) is allowed 6 % (measured
    # 0.3 % on the rolling course to 5.1 % on the steep one).
    gaps = reference_gaps[kind]
    print(kind, {name: round(gap, 3) for name, gap in gaps.items()})
    assert gaps["default"] < 0.3
    assert gaps["fine"] < 0.1
    assert gaps["paper"] < 6.0
    for name in PRESETS:
        assert gaps[name] > -0.1  # the reference is a local optimum at least as good as `fine`


def test_refining_the_grid_never_slows_the_plan() -> None:
    # paper → default → fine adds nodes, powers and accuracy: finish times must not increase
    # beyond the DP's own accuracy (0.02 %).
    course = generated_course("rolling", 3000.0)
    times = [solve(course, RIDER, SUB_14, preset=name).total_time_s for name in PRESETS]
    assert times[1] <= times[0] * (1 + 2e-4)
    assert times[2] <= times[1] * (1 + 2e-4)


# ---------------------------------------------------------------- invariants


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_invariants_on_random_courses(seed: int) -> None:
    course = random_course(seed)
    solution = solve(course, RIDER, SUB_14)
    assert np.all(solution.w_j >= -1e-6)
    assert np.all(solution.w_j <= SUB_14.awc_j + 1e-6)
    # The power is admissible at the step's end (Eq. 5): u ≤ CP + alpha·w_{k+1} above CP.
    limit = SUB_14.cp_w + SUB_14.alpha_per_s * solution.w_j[1:]
    above = solution.power_w > SUB_14.cp_w
    assert np.all(solution.power_w[above] <= limit[above] + 1.0)
    assert np.all(solution.power_w >= 0.0)
    document = solution.to_dict()
    numbers = [x for key in ("power_w", "speed_mps", "w_j", "time_s") for x in document[key]]
    assert all(math.isfinite(x) for x in numbers)
    json.dumps(document, allow_nan=False)
    # The DP's own estimate and the accurate replay agree within 0.1 %.
    assert solution.dp_time_s == pytest.approx(solution.total_time_s, rel=1e-3)
    assert set(solution.mode) <= {"max", "singular", "cp", "coast", "recover"}


def test_replan_from_a_state_on_the_optimal_path_keeps_the_plan() -> None:
    # Bellman's principle (Section VII): the rest of an optimal path is optimal from any state on
    # it. The re-plan shares the step edges and the speed bands, so the remaining time agrees
    # within 0.1 %.
    course = generated_course("hilly", 3000.0)
    solution = solve(course, RIDER, SUB_14)
    k = solution.power_w.size // 2
    again = solve(
        course,
        RIDER,
        SUB_14,
        from_distance_m=float(solution.distance_m[k]),
        v0_mps=float(solution.speed_mps[k]),
        w0_j=float(solution.w_j[k]),
    )
    remaining = solution.total_time_s - solution.time_s[k]
    assert again.total_time_s == pytest.approx(remaining, rel=1e-3)
    assert again.distance_m[0] == pytest.approx(solution.distance_m[k])
    np.testing.assert_allclose(again.power_w, solution.power_w[k:], atol=15.0)


def test_a_replan_from_a_step_edge_keeps_the_course_steps() -> None:
    # prepare's contract: the edges are the whole course's, so a re-plan that starts on one of
    # them solves the same steps as the whole-course solve from there on, with the same forces
    course = generated_course("rolling")
    whole = prepare(course, RIDER, step_m=100.0)
    start = 10
    replan = prepare(course, RIDER, step_m=100.0, start_m=float(whole.edges_m[start]))
    np.testing.assert_array_equal(replan.edges_m, whole.edges_m[start:])
    np.testing.assert_allclose(replan.step_resistance_n, whole.step_resistance_n[start:])
    np.testing.assert_allclose(replan.step_drag_kg_m, whole.step_drag_kg_m[start:])


def test_a_prepared_course_answers_for_its_own_rider_step_and_start() -> None:
    """The preparation kept for a course is never handed to another rider, step or start.

    On a flat course the resistance of Eq. (9) is m·g·Crr on every step: 70 kg give
    70·9.80665·0.004 = 2.746 N, 80 kg 3.138 N. 2.5 km in 100 m steps is 25 steps, in 50 m steps
    50; a re-plan from 1 km has the 15 steps from there.
    """
    course = generated_course("flat")
    heavier = Rider(total_mass_kg=80.0, cda_m2=RIDER.cda_m2, crr=RIDER.crr)
    first = prepare(course, RIDER, step_m=100.0)
    solve(course, RIDER, SUB_14)
    again = prepare(course, RIDER, step_m=100.0)
    np.testing.assert_array_equal(again.edges_m, first.edges_m)
    np.testing.assert_allclose(again.step_resistance_n, 70.0 * 9.80665 * 0.004, rtol=1e-12)
    np.testing.assert_allclose(
        prepare(course, heavier, step_m=100.0).step_resistance_n, 80.0 * 9.80665 * 0.004, rtol=1e-12
    )
    assert prepare(course, RIDER, step_m=50.0).edges_m.size == 51
    from_1_km = prepare(course, RIDER, step_m=100.0, start_m=1000.0).edges_m
    np.testing.assert_allclose(from_1_km, np.arange(1000.0, 2501.0, 100.0))
    assert prepare(course, RIDER, step_m=100.0).edges_m.size == 26


# ---------------------------------------------------------------- the paper's Fig. 9


def test_paper_grid_on_the_flat_starts_hard_then_rides_near_cp() -> None:
    # Fig. 9, flat road: all-out first, then about CP. The paper preset keeps the paper's grid;
    # after the first 300 m the mean power lies within 10 % of CP.
    course = generated_course("flat", 5000.0)
    solution = solve(course, RIDER, SUB_14, preset="paper")
    assert solution.mode[0] == "max"
    assert solution.power_w[0] > 1.5 * SUB_14.cp_w
    later = solution.power_w[3:]
    assert abs(later.mean() / SUB_14.cp_w - 1.0) < 0.10


def test_paper_grid_labels_the_modes_of_a_flat_a_descent_and_a_climb() -> None:
    """The Eq. (34) labels where the mode is known: 3 km flat, 1 km at −12 %, 1 km at +8 %.

    The flat start is all-out (Fig. 9): step 0 is `max`. The long flat middle rides the
    singular arc of Eq. (33) at about CP: steps 1-29 are `cp` or `singular`. On the steep
    descent the paper's v ≤ 16 m/s grid leaves nothing to gain by pedalling, so the plan coasts
    (measured: 7 of the 10 steps); gravity speeds the rider up by more than 2 % a step there,
    so a step below CP is `coast` or `recover`, never a speed-holding `singular`.
    """
    grade = np.concatenate((np.zeros(120), np.full(40, -0.12), np.full(40, 0.08)))
    solution = solve(course_from_grades(grade, "flat, descent, climb"), RIDER, SUB_14,
                     preset="paper")  # fmt: skip
    modes = np.array(solution.mode)
    assert modes[0] == "max"
    assert set(modes[1:30]) <= {"cp", "singular"}
    descent = slice(30, 40)
    assert np.count_nonzero(modes[descent] == "coast") >= 6
    below_cp = solution.power_w[descent] < SUB_14.cp_w
    assert set(modes[descent][below_cp]) <= {"coast", "recover"}
    assert np.all(solution.power_w[descent][modes[descent] == "coast"] < 0.01 * SUB_14.cp_w)


def test_paper_grid_on_a_mild_hilly_course_puts_power_on_the_climbs() -> None:
    # Fig. 9, Greenville: more power uphill than downhill (measured 274 W against 247 W on ±4 %
    # over 5 km; 15 W is the margin asserted).
    course = generated_course("hilly", 5000.0)
    solution = solve(course, RIDER, SUB_14, preset="paper")
    grade = np.interp(0.5 * (solution.distance_m[:-1] + solution.distance_m[1:]),
                      course.distance_m[:-1] + 12.5, course.grade)  # fmt: skip
    assert solution.power_w[grade > 0.02].mean() > solution.power_w[grade < -0.02].mean() + 15.0


def test_paper_grid_on_a_steep_course_is_bang_bang() -> None:
    """Fig. 9, Leysin: all-out on the climbs, rest on the descents.

    On 16 % climbs separated by −8 % descents the `paper` grid rides most climbing steps at the
    limit or at CP and coasts or recovers on most descending ones: bang-bang between the top of
    Eq. (34) and its bottom. With `default` the descents are ridden faster than 16 m/s and the
    rider keeps pedalling there (about CP): the paper's coasting on descents comes from its
    v ≤ 16 m/s grid (the speed is clamped to 16 m/s, so pedalling there earns nothing), not from
    the optimum, which the `default` grid finds 1-3 % faster.
    """
    s = (np.arange(240) + 0.5) * SECTION_M
    course = course_from_grades(np.where((s // 600) % 2 == 0, 0.16, -0.08), "steep")
    solution = solve(course, RIDER, SUB_14, preset="paper")
    middle = 0.5 * (solution.distance_m[:-1] + solution.distance_m[1:])
    climbing = (middle // 600) % 2 == 0
    modes = np.array(solution.mode)
    assert np.mean(np.isin(modes[~climbing], ("coast", "recover"))) > 0.5
    assert solution.power_w[climbing].mean() > SUB_14.cp_w
    default = solve(course, RIDER, SUB_14)
    assert default.total_time_s < solution.total_time_s


# ---------------------------------------------------------------- bad input


IMPOSSIBLE = [
    ({"preset": "coarse"}, "preset = 'coarse' is not one of paper, default, fine"),
    ({"step_m": -100.0}, "step_m = -100 is outside 1–5000 m"),
    ({"v_nodes": 1}, "v_nodes = 1 is outside 2–2000"),
    ({"w_nodes": -5}, "w_nodes = -5 is outside 2–2000"),
    ({"u_nodes": 2.5}, "u_nodes = 2.5 is not a whole number of nodes"),
    ({"v0_mps": 0.0}, "v0_mps = 0 is outside 0.1–30.0 m/s; 0.1 m/s is a standing start"),
    ({"w0_j": 9000.0}, "w0_j = 9000 J is outside 0–7841 J"),
    ({"w0_j": -1.0}, "w0_j = -1 J is outside 0–7841 J"),
    ({"from_distance_m": 2600.0}, "from_distance_m = 2600 m is beyond the end of the course"),
    ({"from_distance_m": -1.0}, "from_distance_m = -1 m is not on the course"),
]


@pytest.mark.parametrize(("options", "words"), IMPOSSIBLE)
def test_impossible_options_are_refused(options: dict, words: str) -> None:
    with pytest.raises(InputError, match=re.escape(words)):
        solve(generated_course("flat"), RIDER, SUB_14, **options)


@pytest.mark.parametrize(("options", "words"), IMPOSSIBLE)
def test_the_core_and_a_request_refuse_in_the_same_words(options: dict, words: str) -> None:
    """One rule, one message (`pacinglab.ranges`): the solver called directly and a request of
    the CLI or the API refuse the same option with the same sentence."""
    from pacinglab.athlete_profile import parse_athlete
    from pacinglab.solver.request import SolveRequest

    course = generated_course("flat")
    with pytest.raises(InputError) as direct:
        solve(course, RIDER, SUB_14, **options)
    athlete = parse_athlete({"name": "S14", **TABLE_II[14]})
    with pytest.raises(InputError) as requested:
        SolveRequest.from_options(course, athlete, options).validate()
    assert str(direct.value) == str(requested.value)


def test_a_wall_the_athlete_cannot_climb_is_refused_naming_where() -> None:
    # A 60 % wall from 1.0 to 1.3 km: its resistance, 70·9.81·sin(31°) ≈ 354 N, needs 177 W at
    # the stall speed 0.5 m/s; with 200 W at most and 2 kJ above a CP of 150 W the athlete
    # falls to 150 W within seconds and stalls.
    s = (np.arange(100) + 0.5) * SECTION_M
    course = course_from_grades(np.where((s > 1000) & (s < 1300), 0.6, 0.0), "wall")
    athlete = Physiology(cp_w=150.0, awc_j=2000.0, alpha_per_s=0.04, max_power_w=200.0)
    with pytest.raises(InputError, match=r"cannot finish.*1\.[0-3]\d km"):
        solve(course, RIDER, athlete)
