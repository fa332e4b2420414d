"""A done solve's `result` is the solution document as the solver wrote it, key for key, and
it validates against the OpenAPI document's `SolveRead`, which names every key and takes none
it does not name: a plain solve, its copy for the same request, one with a target time and
insights (`constraint`, `insights`), and one into the wind on a course with positions (`wind`,
`speed_limits`)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import jsonschema_rs

from pacinglab.solves.models import Solve
from pacinglab.solves.result_schema import SolutionDocument

from .api_setup import add_athlete, add_course, add_winding_course, make_person, solve_done

API = "/api/v1"
OPTIONAL = ("provenance", "constraint", "insights", "speed_limits", "wind")


def _validator(client) -> Any:
    document = client.app.openapi()
    return jsonschema_rs.Draft202012Validator(
        {"$ref": "#/components/schemas/SolveRead", "components": document["components"]}
    )


def _stored(runtime, solve_id: int) -> dict[str, Any]:
    with runtime.session_factory() as db_session:
        return db_session.get(Solve, solve_id).result


def test_every_kind_of_result_round_trips_and_validates(client, runtime, tmp_path: Path) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, hill_id = add_athlete(client, coach), add_course(client, coach)
    winding_id = add_winding_course(client, coach, tmp_path)
    plain = solve_done(client, coach, athlete_id, hill_id, {})
    target_s = round(plain["result"]["total_time_s"] + 20.0)
    solves = {
        "plain": plain,
        "copy": solve_done(client, coach, athlete_id, hill_id, {}),
        "target": solve_done(
            client, coach, athlete_id, hill_id, {"target_time_s": target_s, "insights": True}
        ),
        # the winding course heads east: a wind from the east is a headwind; it has positions,
        # so its corners cap the speed
        "wind": solve_done(
            client,
            coach,
            athlete_id,
            winding_id,
            {"preset": "paper", "wind_speed_mps": 6.0, "wind_from_deg": 90.0},
        ),
    }
    present = {
        label: {key for key in OPTIONAL if key in solve["result"]}
        for label, solve in solves.items()
    }
    assert present == {
        "plain": {"provenance"},
        "copy": {"provenance"},
        "target": {"provenance", "constraint", "insights"},
        "wind": {"provenance", "speed_limits", "wind"},
    }
    assert solves["copy"]["result"]["provenance"]["reused_from_solve_id"] == plain["id"]
    assert "reused_from_solve_id" not in plain["result"]["provenance"]
    assert solves["target"]["result"]["constraint"]["target_time_s"] == target_s

    validator = _validator(client)
    for label, solve in solves.items():
        stored = _stored(runtime, solve["id"])
        assert solve["result"] == stored, label  # nothing dropped, added or changed
        assert SolutionDocument.model_validate(stored).model_dump(mode="json") == stored, label
        errors = [error.message for error in validator.iter_errors(solve)]
        assert not errors, f"{label}: {errors[:3]}"
        for key in present[label]:  # each object is pinned: a key it does not name is refused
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
