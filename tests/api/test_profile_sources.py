"""Where each profile value came from, as the athlete page reads it (`GET
/athletes/{id}/history`, newest first): typed in is `manual`, never given is `default` with the
default it took (or none), an optional value emptied goes back to `default`. A fit's values
are `lab_test` (test_flow.py)."""

from __future__ import annotations

from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, make_person

API = "/api/v1"


def latest_sources(client, athlete_id: int, headers: dict[str, str]) -> dict[str, tuple]:
    """Each key's newest history entry: (source, value, lab_test_id)."""
    answer = client.get(f"{API}/athletes/{athlete_id}/history?limit=100", headers=headers)
    assert answer.status_code == 200, answer.text
    latest: dict[str, tuple] = {}
    for entry in answer.json()["items"]:
        latest.setdefault(entry["key"], (entry["source"], entry["value"], entry["lab_test_id"]))
    return latest


def test_values_never_given_are_defaults_and_typed_ones_by_hand(client, runtime: Runtime) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    created = client.post(
        f"{API}/athletes",
        json={"name": "Sub 14", "profile": {**SUBJECT_14, "bike_mass_kg": 7.2}},
        headers=headers,
    )
    assert created.status_code == 201, created.text
    athlete_id = created.json()["id"]

    latest = latest_sources(client, athlete_id, headers)
    given = {key: ("manual", value, None) for key, value in SUBJECT_14.items()}
    assert {key: latest[key] for key in given} == given
    assert latest["bike_mass_kg"] == ("manual", 7.2, None)
    # AthleteProfile's defaults (backend/pacinglab/athlete_profile.py): rider 70 kg, CdA 0.32 m²,
    # Crr 0.004, drivetrain efficiency 1.0 and air density 1.225 kg/m³; P_GET has none
    assert {key: latest[key] for key in DEFAULTS} == {
        key: ("default", value, None) for key, value in DEFAULTS.items()
    }

    changed = client.patch(
        f"{API}/athletes/{athlete_id}", json={"cda_m2": 0.25, "alpha_per_s": None}, headers=headers
    )
    assert changed.status_code == 200, changed.text
    assert changed.json()["profile"]["alpha_per_s"] is None  # emptied: back to none
    latest = latest_sources(client, athlete_id, headers)
    assert latest["cda_m2"] == ("manual", 0.25, None)
    assert latest["alpha_per_s"] == ("default", None, None)


DEFAULTS = {
    "mass_kg": 70.0,
    "cda_m2": 0.32,
    "crr": 0.004,
    "drivetrain_efficiency": 1.0,
    "air_density_kg_m3": 1.225,
    "p_get_w": None,
}
