"""`GET /solve-options` describes every solve option as `SolveOptions` declares it: its range is
`pacinglab.ranges.RANGES`' and its default the model's, and a real `POST /solves` refuses a
value just outside a described range at that option's `loc`."""

from __future__ import annotations

from pacinglab.ranges import RANGES
from pacinglab.solver.grid import PRESETS
from pacinglab.solves.schemas import OPTION_GROUPS, SolveOptions

from support.api import add_athlete, add_course, assert_problem, make_person

API = "/api/v1"


def described(client, person) -> dict:
    answer = client.get(f"{API}/solve-options", headers=person.headers)
    assert answer.status_code == 200, answer.text
    return answer.json()


def test_every_option_of_the_model_is_described_with_its_range_and_default(client) -> None:
    coach = make_person(client.app.state.runtime, "coach@example.org")
    document = described(client, coach)
    options = document["options"]
    # every field, once, in the model's order
    assert [option["key"] for option in options] == list(SolveOptions.model_fields)
    assert [group["key"] for group in document["groups"]] == list(OPTION_GROUPS)
    for option in options:
        key = option["key"]
        assert option["default"] == SolveOptions.model_fields[key].default, key
        assert option["label"] and option["group"] in OPTION_GROUPS, key
        if key in RANGES:
            low, high, unit = RANGES[key]
            assert (option["minimum"], option["maximum"], option["unit"]) == (low, high, unit)
            assert option["type"] in ("number", "integer"), key
    labels = [option["label"] for option in options]
    assert len(set(labels)) == len(labels)  # no two fields of the form read the same
    by_key = {option["key"]: option for option in options}
    # the options bounded by the athlete's AWC or the course's length: from 0, no fixed top
    for key in ("w0_j", "reserve_j", "from_distance_m"):
        assert (by_key[key]["minimum"], by_key[key]["maximum"]) == (0.0, None)
    assert {choice["value"] for choice in by_key["preset"]["choices"]} == set(PRESETS)
    for key in ("trainer", "insights"):
        assert by_key[key]["type"] == "boolean"
        assert [choice["value"] for choice in by_key[key]["choices"]] == [False, True]
    assert by_key["v_nodes"]["type"] == "integer"
    # the main form's options have no heading; every other group has one
    titles = {group["key"]: group["title"] for group in document["groups"]}
    assert titles["main"] is None and all(titles[key] for key in titles if key != "main")


def test_a_value_just_outside_a_described_range_is_refused_at_its_field(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    document = described(client, coach)

    def post(options: dict):
        return client.post(
            f"{API}/solves",
            json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
            headers=coach.headers,
        )

    ranged = [o for o in document["options"] if o["type"] in ("number", "integer")]
    checked = 0
    for option in ranged:
        step = 1 if option["type"] == "integer" else 0.001 * max(1.0, abs(option["minimum"]))
        outside = [option["minimum"] - step]
        if option["maximum"] is not None:
            outside.append(option["maximum"] + (1 if option["type"] == "integer" else step))
        for value in outside:
            refused = assert_problem(post({option["key"]: value}), 422)
            assert refused["errors"][0]["loc"] == ["body", "options", option["key"]], value
            checked += 1
    assert checked == 2 * len(ranged) - 3  # w0_j, reserve_j and from_distance_m have no top
    assert queue.jobs == []
    # every described default is taken, and means what giving no option at all means
    defaults = {option["key"]: option["default"] for option in document["options"]}
    taken, bare = post(defaults), post({})
    assert (taken.status_code, bare.status_code) == (202, 202), taken.text
    assert taken.json()["options"] == bare.json()["options"]


def test_the_description_needs_a_sign_in(client) -> None:
    assert_problem(client.get(f"{API}/solve-options"), 401)
