"""The new-solve form's rider, start, re-plan and grid options: each refusal next to its field,
then a solve asked for with all of them (fixtures in conftest.py)."""

from __future__ import annotations

import re

import httpx

from support.browser import Site


def refusal(page, label: str, value: str, field: str) -> str:
    """Fill `label` with `value`, submit, and read the message shown next to `field`."""
    page.get_by_label(label, exact=True).fill(value)
    page.get_by_role("button", name="Start the solve").click()
    message = page.locator(f'[data-field="{field}"] .error-message')
    message.wait_for()
    text = message.inner_text()
    page.get_by_label(label, exact=True).fill("")
    return text


def test_every_option_is_refused_next_to_its_field_then_taken(coach_page, site: Site):
    page = coach_page
    # the demo athlete's AWC as it stands (a 3MT test elsewhere may have refitted it)
    awc_j = httpx.get(
        f"{site.base_url}/api/v1/athletes/{site.athlete_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()["profile"]["awc_j"]
    page.goto("/solves/new")
    page.get_by_label("Athlete").select_option(label="Subject 14 (Table II)")
    assert f"0–{awc_j:g} J" in refusal(page, "W' balance at the start (J)", "99999", "w0_j")
    assert "0–1 kg·m²" in refusal(page, "Wheel inertia (kg·m²)", "14", "wheel_inertia_kg_m2")
    assert "1–5000 m" in refusal(page, "Step length (m)", "0.5", "step_m")
    assert "2–2000" in refusal(page, "Speed nodes", "1", "v_nodes")
    assert "is not a whole number of nodes" in refusal(page, "Power nodes", "40.5", "u_nodes")
    assert "beyond the end of" in refusal(page, "Re-plan from (m)", "99000", "from_distance_m")
    # time ridden with no re-plan point is a slip, refused next to its own field
    assert "re-plan point" in refusal(page, "Time already ridden (s)", "600", "elapsed_s")
    assert page.locator(".form-group-error").count() == 1  # only the last refusal is shown

    for label, value in (
        ("Wheel inertia (kg·m²)", "0.14"),
        ("W' balance at the start (J)", "5000"),
        ("Re-plan from (m)", "10000"),
        ("Time already ridden (s)", "1000"),
        ("Step length (m)", "200"),
        ("Speed nodes", "21"),
        ("W' balance nodes", "25"),
        ("Power nodes", "25"),
    ):
        page.get_by_label(label, exact=True).fill(value)
    page.get_by_role("button", name="Start the solve").click()
    page.wait_for_url(re.compile(r"/solves/\d+$"))
    solve_id = int(page.url.rsplit("/", 1)[1])
    options = httpx.get(
        f"{site.base_url}/api/v1/solves/{solve_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()["options"]
    assert {name: options[name] for name in ("wheel_inertia_kg_m2", "w0_j", "from_distance_m")} == {
        "wheel_inertia_kg_m2": 0.14,
        "w0_j": 5000.0,
        "from_distance_m": 10000.0,
    }
    assert (options["elapsed_s"], options["step_m"]) == (1000.0, 200.0)
    assert (options["v_nodes"], options["w_nodes"], options["u_nodes"]) == (21, 25, 25)
    # the corner limits were left on: the default grip stored (docs/solver.md, 4 m/s²)
    assert (options["lateral_accel_mps2"], options["spin_out_mps"]) == (4.0, None)


def test_the_bounds_and_the_corner_limits_are_refused_or_taken(coach_page, site: Site):
    page = coach_page
    page.goto("/solves/new")
    page.get_by_label("Athlete").select_option(label="Subject 14 (Table II)")
    # the ranges of backend/pacinglab/ranges.py, named next to the field
    assert "0.5–12" in refusal(page, "Corner grip (m/s²)", "40", "lateral_accel_mps2")
    assert "5–40" in refusal(page, "Spin-out speed (m/s)", "2", "spin_out_mps")
    assert "30–2500" in refusal(page, "Average power cap (W)", "5", "max_avg_power_w")
    page.get_by_label("W' left at the finish (J)", exact=True).fill("1000")
    page.get_by_label("Spin-out speed (m/s)", exact=True).fill("20")
    page.get_by_label("Corner speed limits").select_option("off")
    page.get_by_role("button", name="Start the solve").click()
    page.wait_for_url(re.compile(r"/solves/\d+$"))
    solve_id = int(page.url.rsplit("/", 1)[1])
    options = httpx.get(
        f"{site.base_url}/api/v1/solves/{solve_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()["options"]
    # "Off" sends null, the one option whose null is not the default
    assert (options["reserve_j"], options["spin_out_mps"]) == (1000.0, 20.0)
    assert options["lateral_accel_mps2"] is None
