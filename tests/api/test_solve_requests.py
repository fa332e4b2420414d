"""`POST /solves` and `/solves/batch` refuse at once, with a problem document naming the
option, whatever the solve job would refuse; nothing is queued."""

from __future__ import annotations

from support.api import SUBJECT_14, add_athlete, add_course, assert_problem, make_person, wait_until

API = "/api/v1"
AWC_J = SUBJECT_14["awc_j"]  # 7841 J, Table II subject 14


BAD_OPTIONS = [
    # (options, the field named in errors[].loc, words of the detail)
    ({"v0_mps": 0}, "v0_mps", "v0_mps = 0 is outside 0.1–30.0 m/s; 0.1 m/s is a standing start"),
    ({"v0_mps": 1e-320}, "v0_mps", "v0_mps = 1e-320 is outside 0.1–30.0 m/s"),
    ({"w0_j": AWC_J + 159}, "w0_j", "w0_j = 8000 J is outside 0–7841 J (0 up to the athlete's AWC"),
    ({"from_distance_m": 2_500}, "from_distance_m", "is beyond the end of the course (2000 m)"),
    # the API allowed 40 m/s before; the range is the CLI's
    ({"wind_speed_mps": 35}, "wind_speed_mps", "wind_speed_mps = 35 is outside 0–30 m/s"),
    ({"temperature_c": 95}, "temperature_c", "temperature_c = 95 is outside -30–50 °C"),
    ({"max_power_w": 10}, "max_power_w", "max_power_w = 10 is outside 50–2500 W"),
    ({"wheel_inertia_kg_m2": 14}, "wheel_inertia_kg_m2", "did you mean 0.14?"),
    ({"preset": "huge"}, "preset", "preset = 'huge' is not one of paper, default, fine"),
    ({"v_nodes": 1}, "v_nodes", "v_nodes = 1 is outside 2–2000"),
    ({"from_distance_m": 1_000, "elapsed_s": 10}, "elapsed_s", "is 100 m/s on average"),
    ({"reserve_j": -5}, "reserve_j", "reserve_j = -5 J is outside 0–7841 J (0 up to the"),
    ({"reserve_j": AWC_J + 1}, "reserve_j", "reserve_j = 7842 J is outside 0–7841 J"),
    ({"max_avg_power_w": 10}, "max_avg_power_w", "max_avg_power_w = 10 is outside 30–2500 W"),
    ({"target_time_s": -60}, "target_time_s", "target_time_s = -60 is outside 10–172800 s"),
    ({"max_avg_power_w": 200, "target_time_s": 600}, "target_time_s", "do not go together"),
    ({"insights": True, "preset": "paper"}, "insights", "insights = true with preset = 'paper'"),
    ({"lateral_accel_mps2": 40}, "lateral_accel_mps2", "lateral_accel_mps2 = 40 is outside 0.5–12"),
    ({"spin_out_mps": 2}, "spin_out_mps", "spin_out_mps = 2 is outside 5–40 m/s"),
]  # fmt: skip


def test_bad_options_are_422_at_request_time(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    for options, field, words in BAD_OPTIONS:
        answer = client.post(
            f"{API}/solves",
            json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
            headers=coach.headers,
        )
        document = assert_problem(answer, 422, words)
        assert document["type"] == "urn:pacinglab:problem:invalid-input", options
        assert document["errors"] == [
            {"loc": ["body", "options", field], "msg": document["detail"], "type": "value_error"}
        ]
    # types are the schema's: a fraction of a node is refused by field too
    fraction = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": {"u_nodes": 2.5}},
        headers=coach.headers,
    )
    refused = assert_problem(fraction, 422)
    assert refused["errors"][0]["loc"] == ["body", "options", "u_nodes"]
    # in the words the core solver and the CLI use (pacinglab.ranges.check_nodes)
    assert refused["errors"][0]["msg"] == "u_nodes = 2.5 is not a whole number of nodes"
    assert queue.jobs == []
    assert client.get(f"{API}/solves", headers=coach.headers).json()["total"] == 0


def test_a_batch_names_the_pair_it_refuses_and_queues_none(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    strong, weak = add_athlete(client, coach), add_athlete(client, coach, awc_j=5_000.0)
    course_id = add_course(client, coach)
    pairs = [
        {"athlete_id": strong, "course_id": course_id},
        {"athlete_id": weak, "course_id": course_id},
    ]
    # 6 kJ is within subject 14's 7841 J but above the second athlete's 5 kJ
    answer = client.post(
        f"{API}/solves/batch",
        json={"pairs": pairs, "options": {"w0_j": 6_000.0}},
        headers=coach.headers,
    )
    document = assert_problem(
        answer,
        422,
        f"pairs[1] (athlete {weak} on course {course_id}): w0_j = 6000 J is outside 0–5000 J",
    )
    assert document["errors"][0]["loc"] == ["body", "options", "w0_j"]
    assert queue.jobs == []
    assert client.get(f"{API}/solves", headers=coach.headers).json()["total"] == 0


def test_a_solve_stores_its_options_as_validated(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    options = {
        "temperature_c": 28.0, "wind_speed_mps": 3.0, "wind_from_deg": 90.0, "max_power_w": 800.0,
        "wheel_inertia_kg_m2": 0.14, "trainer_resistance_n": 15.5, "preset": "paper",
        "v0_mps": 0.1, "w0_j": 5_000.0, "from_distance_m": 500.0, "elapsed_s": 60.0,
    }  # fmt: skip
    answer = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete_id, "course_id": course_id, "options": options},
        headers=coach.headers,
    )
    assert answer.status_code == 202, answer.text
    # every option named, those not given at their defaults
    defaults = {"trainer": False, "step_m": None, "v_nodes": None, "w_nodes": None, "u_nodes": None,
                "reserve_j": None, "max_avg_power_w": None, "target_time_s": None,
                "insights": False, "lateral_accel_mps2": 4.0, "spin_out_mps": None,
                "cda_sd_pct": 3.0, "mass_sd_kg": 1.0, "crr_sd_pct": 10.0}  # fmt: skip
    assert answer.json()["options"] == {**options, **defaults}
    assert queue.jobs == [("solve", answer.json()["id"])]


def test_a_pairs_own_options_are_merged_over_the_batchs(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    pair = {"athlete_id": athlete_id, "course_id": course_id}
    answer = client.post(
        f"{API}/solves/batch",
        json={
            "pairs": [
                pair,
                {**pair, "options": {"preset": "paper", "v0_mps": 0.1}},
                {**pair, "options": {}},
            ],
            "options": {"preset": "fine", "wind_speed_mps": 2.0},
            "race_date": "2027-05-16",
        },
        headers=coach.headers,
    )
    assert answer.status_code == 202, answer.text
    # one race for the whole batch: each solve has its date
    assert [solve["race_date"] for solve in answer.json()["solves"]] == ["2027-05-16"] * 3
    stored = [solve["options"] for solve in answer.json()["solves"]]
    # the batch's options for a pair without its own; the pair's keys win, the rest the batch's
    assert [(o["preset"], o["wind_speed_mps"], o["v0_mps"]) for o in stored] == [
        ("fine", 2.0, 1.0),
        ("paper", 2.0, 0.1),
        ("fine", 2.0, 1.0),
    ]
    assert len(queue.jobs) == 3


def test_a_pairs_bad_option_is_named_under_the_pair(recorded_client) -> None:
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    strong, weak = add_athlete(client, coach), add_athlete(client, coach, awc_j=5_000.0)
    course_id = add_course(client, coach)
    pairs = [
        {"athlete_id": strong, "course_id": course_id, "options": {"w0_j": 6_000.0}},
        {"athlete_id": weak, "course_id": course_id, "options": {"w0_j": 6_000.0}},
    ]
    # 6 kJ is within subject 14's 7841 J, above the second athlete's 5 kJ: pair 1's own option
    answer = client.post(f"{API}/solves/batch", json={"pairs": pairs}, headers=coach.headers)
    document = assert_problem(
        answer,
        422,
        f"pairs[1] (athlete {weak} on course {course_id}): w0_j = 6000 J is outside 0–5000 J",
    )
    assert document["errors"][0]["loc"] == ["body", "pairs", 1, "options", "w0_j"]
    # a misspelt key of a pair's options is refused by the schema, under the pair
    pairs[1]["options"] = {"presett": "paper"}
    answer = client.post(f"{API}/solves/batch", json={"pairs": pairs}, headers=coach.headers)
    document = assert_problem(answer, 422, "did you mean preset?")
    assert document["errors"][0]["loc"] == ["body", "pairs", 1, "options", "presett"]
    assert queue.jobs == []


def test_a_pairs_options_reach_its_solve_and_say_when_they_do_nothing(client, runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    pair = {"athlete_id": athlete_id, "course_id": course_id}
    # the course is a CSV of distance and elevation: no positions, so no corners to cap
    answer = client.post(
        f"{API}/solves/batch",
        json={"pairs": [pair, {**pair, "options": {"preset": "paper", "lateral_accel_mps2": 2.5}}]},
        headers=coach.headers,
    )
    assert answer.status_code == 202, answer.text
    base, own = (
        wait_until(client, f"{API}/solves/{solve['id']}", coach.headers)
        for solve in answer.json()["solves"]
    )
    assert (base["status"], own["status"]) == ("done", "done"), (base["error"], own["error"])
    assert (base["result"]["preset"], own["result"]["preset"]) == ("default", "paper")
    assert own["result"]["provenance"]["options"]["lateral_accel_mps2"] == 2.5
    assert base["total_time_s"] != own["total_time_s"]  # another grid, another optimum
    note = (
        "lateral_accel_mps2 = 2.5 m/s² has no effect: the course has no positions (latitude "
        "and longitude), so no corners cap the speed; a GPX, TCX, FIT or GeoJSON course has them"
    )
    assert note in own["result"]["notes"]
    assert not any("lateral_accel_mps2" in line for line in base["result"]["notes"])


def test_a_cap_and_a_target_meeting_only_once_merged_are_refused_under_the_pair(
    recorded_client,
) -> None:
    """The schema can state that one options object holds a power cap or a target time, not
    both; a batch's cap and a pair's target meet only when merged, so the merged options are
    checked as one request: refused under the pair, nothing queued."""
    client, queue = recorded_client
    coach = make_person(client.app.state.runtime, "coach@example.org")
    athlete_id, course_id = add_athlete(client, coach), add_course(client, coach)
    pair = {"athlete_id": athlete_id, "course_id": course_id}
    answer = client.post(
        f"{API}/solves/batch",
        json={
            "pairs": [pair, {**pair, "options": {"target_time_s": 2000.0}}],
            "options": {"max_avg_power_w": 230.0},
        },
        headers=coach.headers,
    )
    assert answer.status_code == 422, answer.text
    document = answer.json()
    assert document["detail"].startswith("pairs[1]"), document["detail"]
    assert "target_time_s" in document["detail"] and "max_avg_power_w" in document["detail"]
    assert queue.jobs == []
