"""The speed limits as API options: absent is the default grip, null turns the corner caps
off, and the stored options say which; a solve on a course with positions reports the finish
with and without them."""

from __future__ import annotations

from pacinglab.physics.descents import DEFAULT_LATERAL_ACCEL_MPS2

from support.api import add_athlete, add_course, make_person

API = "/api/v1"


def test_null_turns_the_corner_caps_off_and_is_stored_so(recorded_client) -> None:
    client, _ = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    stored = {}
    for label, options in (
        ("absent", {}),
        ("null", {"lateral_accel_mps2": None}),
        ("given", {"lateral_accel_mps2": 6.5, "spin_out_mps": 19.0}),
    ):
        answer = client.post(
            f"{API}/solves",
            json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
            headers=coach.headers,
        )
        assert answer.status_code == 202, answer.text
        stored[label] = answer.json()["options"]
    assert stored["absent"]["lateral_accel_mps2"] == DEFAULT_LATERAL_ACCEL_MPS2
    assert stored["absent"]["spin_out_mps"] is None
    assert stored["null"]["lateral_accel_mps2"] is None
    assert (stored["given"]["lateral_accel_mps2"], stored["given"]["spin_out_mps"]) == (6.5, 19.0)
