"""A done solve's `result` is the solution document as the solver wrote it, key for key, and
it validates against the OpenAPI document's `SolveRead`, which names every key and takes none
it does not name: a plain solve (with its finish band), its copy for the same request, one with
a target time and insights (`constraint`, `insights`), and one into the wind on a course with
positions (`wind`, `speed_limits`). Between them they write every key the schema names. A
solve stored before some keys existed still reads, as stored."""

from __future__ import annotations

import copy
import typing
from pathlib import Path
from typing import Any

import jsonschema_rs
from pydantic import BaseModel

from pacinglab.athlete_profile import ATHLETE_KEYS
from pacinglab.solves.models import Solve
from pacinglab.solves.result_schema import SolutionDocument, SolvedAthlete

from support.api import add_athlete, add_course, make_person, solve_done
from support.descents import write_hairpin

API = "/api/v1"
OPTIONAL = (
    "compile_s", "provenance", "constraint", "insights", "speed_limits", "finish_band_s",
    "finish_uncertainty", "wind",
)  # fmt: skip


def _validator(client) -> Any:
    document = client.app.openapi()
    return jsonschema_rs.Draft202012Validator(
        {"$ref": "#/components/schemas/SolveRead", "components": document["components"]}
    )


def _stored(runtime, solve_id: int) -> dict[str, Any]:
    with runtime.session_factory() as db_session:
        return db_session.get(Solve, solve_id).result


def _store(runtime, solve_id: int, result: dict[str, Any]) -> None:
    with runtime.session_factory() as db_session:
        db_session.get(Solve, solve_id).result = result
        db_session.commit()


def _model_of(annotation: Any) -> type[BaseModel] | None:
    """The document model `annotation` names, through `| None` and `list[...]`; None if none."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for argument in typing.get_args(annotation):
        if (model := _model_of(argument)) is not None:
            return model
    return None


def _declared(model: type[BaseModel], into: dict[str, set[str]]) -> dict[str, set[str]]:
    """The keys each model of the document declares, by model name, from `model` down."""
    if model.__name__ not in into:
        into[model.__name__] = set(model.model_fields)
        for field in model.model_fields.values():
            if (inner := _model_of(field.annotation)) is not None:
                _declared(inner, into)
    return into


def _written(
    model: type[BaseModel], document: dict[str, Any], into: dict[str, set[str]]
) -> dict[str, set[str]]:
    """The keys `document` has at each of its objects, by the name of the model that reads it."""
    into.setdefault(model.__name__, set()).update(document)
    for key, value in document.items():
        field = model.model_fields.get(key)
        inner = _model_of(field.annotation) if field is not None else None
        if inner is not None and value is not None:
            for part in value if isinstance(value, list) else [value]:
                _written(inner, part, into)
    return into


def test_every_kind_of_result_round_trips_and_validates(client, runtime, tmp_path: Path) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, hill_id = add_athlete(client, coach), add_course(client, coach)
    hairpin = write_hairpin(tmp_path / "hairpin.geojson")
    hairpin_id = client.post(
        f"{API}/courses",
        files={"file": (hairpin.name, hairpin.read_bytes(), "application/geo+json")},
        headers=coach.headers,
    ).json()["id"]
    plain = solve_done(client, coach, athlete_id, hill_id, {})
    target_s = round(plain["result"]["total_time_s"] + 20.0)
    solves = {
        "plain": plain,
        "copy": solve_done(client, coach, athlete_id, hill_id, {}),
        "target": solve_done(
            client, coach, athlete_id, hill_id, {"target_time_s": target_s, "insights": True}
        ),
        # the hairpin descent has positions, so its corners cap the speed, and its hairpin's
        # cap binds (`test_one_problem`)
        "wind": solve_done(
            client,
            coach,
            athlete_id,
            hairpin_id,
            {"preset": "paper", "wind_speed_mps": 6.0, "wind_from_deg": 90.0},
        ),
    }
    assert solves["wind"]["result"]["speed_limits"]["binding"], "a stretch at a cap is written"
    present = {
        label: {key for key in OPTIONAL if key in solve["result"]}
        for label, solve in solves.items()
    }
    band = {"finish_band_s", "finish_uncertainty"}  # none on the paper's grid or a bounded plan
    assert present == {
        "plain": {"compile_s", "provenance", *band},
        "copy": {"compile_s", "provenance", *band},
        "target": {"compile_s", "provenance", "constraint", "insights"},
        "wind": {"compile_s", "provenance", "speed_limits", "wind"},
    }
    assert solves["copy"]["result"]["provenance"]["reused_from_solve_id"] == plain["id"]
    assert "reused_from_solve_id" not in plain["result"]["provenance"]
    assert solves["target"]["result"]["constraint"]["target_time_s"] == target_s

    # every key the solver writes is declared, at every depth, and every declared key is written
    # by one of these solves: a key added to the document, or to an object in it, fails here
    written: dict[str, set[str]] = {}
    for solve in solves.values():
        _written(SolutionDocument, solve["result"], written)
    declared = _declared(SolutionDocument, {})
    assert set(written) == set(declared)
    differences = {
        name: {"undeclared": written[name] - keys, "never written": keys - written[name]}
        for name, keys in declared.items()
        if written[name] != keys
    }
    assert not differences, differences
    assert set(SolvedAthlete.model_fields) == set(ATHLETE_KEYS)

    validator = _validator(client)
    for label, solve in solves.items():
        stored = _stored(runtime, solve["id"])
        assert solve["result"] == stored, label  # nothing dropped, added or changed
        assert SolutionDocument.model_validate(stored).model_dump(mode="json") == stored, label
        errors = [error.message for error in validator.iter_errors(solve)]
        assert not errors, f"{label}: {errors[:3]}"
        objects = [key for key in present[label] if isinstance(solve["result"][key], dict)]
        for key in objects:  # each object is pinned: a key it does not name is refused
            tampered = copy.deepcopy(solve)
            tampered["result"][key]["unknown_key"] = 1.0
            assert not validator.is_valid(tampered), f"{label}: result.{key} takes any key"


PARTS = (
    ("result",),
    ("result", "start"),
    ("result", "grid"),
    ("result", "provenance"),
    ("result", "provenance", "course"),
    ("result", "provenance", "options"),
)


def test_the_schema_refuses_a_result_with_a_key_more_or_less(client, runtime) -> None:
    """The schema pins the document: a key it does not name, or one of its keys missing, is
    refused at each level (a typo in the solver, or a key a response model would drop)."""
    coach = make_person(runtime, "coach@example.org")
    solve = solve_done(
        client, coach, add_athlete(client, coach), add_course(client, coach), {"preset": "paper"}
    )
    validator = _validator(client)
    assert validator.is_valid(solve)
    taken = []
    for where in PARTS:
        more, less = copy.deepcopy(solve), copy.deepcopy(solve)
        for document in (more, less):
            part = document
            for key in where:
                part = part[key]
            if document is more:
                part["unknown_key"] = 1.0
            else:
                part.pop(next(iter(part)))
        if validator.is_valid(more):
            taken.append(f"{'.'.join(where)} with an unknown key")
        if validator.is_valid(less):
            taken.append(f"{'.'.join(where)} without its first key")
    assert not taken, f"the schema takes {', '.join(taken)}"


def _without(document: dict[str, Any], *paths: str) -> dict[str, Any]:
    """A copy of `document` without the keys at `paths` ("provenance.options.reserve_j")."""
    document = copy.deepcopy(document)
    for path in paths:
        *parents, key = path.split(".")
        part = document
        for parent in parents:
            part = part[parent]
        del part[key]
    return document


BEFORE = {  # what the solver had not yet written, newest first
    "mixed plans": ("constraint.method",),
    "the finish band": (
        "finish_band_s", "finish_uncertainty", "provenance.options.cda_sd_pct",
        "provenance.options.mass_sd_kg", "provenance.options.crr_sd_pct",
        "provenance.athlete.cp_se_w", "provenance.athlete.awc_se_j",
        "provenance.athlete.alpha_se_per_s", "provenance.athlete.recovery_a_se",
        "provenance.athlete.recovery_b_se_w",
    ),
    "speed limits and insights": (
        "provenance.options.insights", "provenance.options.lateral_accel_mps2",
        "provenance.options.spin_out_mps", "constraint.coarse_sweeps",
    ),
    "constraints": (
        "constraint", "provenance.options.reserve_j", "provenance.options.max_avg_power_w",
        "provenance.options.target_time_s",
    ),
    "the gas exchange threshold": ("provenance.athlete.p_get_w",),
    "provenance": ("provenance", "compile_s", "start.elapsed_s"),
}  # fmt: skip
"""Keys the solution document gained after solves were first stored (`git log -S` of each), so
that a solve stored before them has none of them."""


def test_a_solve_stored_before_some_keys_existed_still_reads(client, runtime) -> None:
    """Each shape the stored documents have had, back to the first stored solves (no
    `provenance`, no `compile_s`), reads with 200, as stored (no key added, not even as null),
    and validates against the OpenAPI document; a key the schema does not name (a document a
    newer solver wrote) is passed through, not refused with a 500."""
    coach = make_person(runtime, "coach@example.org")
    solve = solve_done(
        client, coach, add_athlete(client, coach), add_course(client, coach), {"reserve_j": 500.0}
    )
    assert {"constraint", "finish_band_s", "provenance"} <= set(solve["result"])
    validator, url = _validator(client), f"{API}/solves/{solve['id']}"
    removed: list[str] = []
    for shape, keys in BEFORE.items():
        removed.extend(keys)
        old = _without(solve["result"], *removed)
        _store(runtime, solve["id"], old)
        answer = client.get(url, headers=coach.headers)
        assert answer.status_code == 200, f"before {shape}: {answer.text}"
        assert answer.json()["result"] == old, f"before {shape}"
        errors = [error.message for error in validator.iter_errors(answer.json())]
        assert not errors, f"before {shape}: {errors[:3]}"

    newer = copy.deepcopy(solve["result"])
    newer["pace_zones"] = [1, 2]
    newer["start"]["cadence_rpm"] = 90.0
    _store(runtime, solve["id"], newer)
    answer = client.get(url, headers=coach.headers)
    assert answer.status_code == 200, answer.text
    assert answer.json()["result"] == newer
