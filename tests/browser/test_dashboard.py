"""The dashboard in a real browser against a real server (fixtures in conftest.py).

Each test's page fails it on a request off the machine or a console error (the `page`
fixture), so every test below also checks that.
"""

from __future__ import annotations

import re
import time

import httpx
import numpy as np
import pytest

from pacinglab.api.pages import CONTENT_SECURITY_POLICY, DASHBOARD_PATHS
from pacinglab.athlete_profile import parse_athlete, physiology_of, rider_of
from pacinglab.io.courses import read_course
from pacinglab.physics.simulate import PowerPlan, simulate
from pacinglab.seed import SUBJECT_14_PROFILE, demo_course_csv

from support.browser import (
    ACCOUNT_EMAIL,
    OTHER_PASSWORD,
    PHONE,
    RIDER_EMAIL,
    Site,
    screenshot,
    session_cookies,
    wait_until_drawn,
)
from support.synthetic import synthetic_three_minute_test
from support.synthetic_intervals import synthetic_interval_test
from support.writers import write_csv

# Table II of the paper, subject 14: the truth the uploaded 3MT is generated from.
CP_W, AWC_J, ALPHA_PER_S = 242.0, 7841.0, 0.0441


def test_a_wrong_password_shows_the_problem_then_signing_in_shows_home(page, site: Site):
    page.goto("/")
    page.get_by_role("button", name="Sign in").wait_for()
    assert page.title() == "Sign in · PacingLab"
    screenshot(page, "sign-in")
    page.get_by_label("Email").fill(site.coach_email)
    page.get_by_label("Password").fill("not the password at all")
    page.get_by_role("button", name="Sign in").click()
    summary = page.locator(".error-summary")
    summary.wait_for()
    # The API's 401 detail, shown where the action was.
    assert "email or password" in summary.inner_text()
    page.get_by_label("Password").fill(site.coach_password)
    page.get_by_role("button", name="Sign in").click()
    page.get_by_role("heading", name="Your athletes").wait_for()
    assert page.get_by_role("link", name="Subject 14 (Table II)").is_visible()
    assert page.get_by_role("link", name="Demo rolling 20 km").is_visible()
    assert page.get_by_text(site.coach_email).is_visible()
    screenshot(page, "home")
    page.get_by_role("button", name="Sign out").click()
    page.get_by_role("button", name="Sign in").wait_for()


def test_home_follows_a_running_solve_until_it_is_done(coach_page, site: Site):
    page = coach_page
    answers = []

    def first_as_running(route):
        # the first list of solves says the seeded (done) solve is still running at 40 %;
        # later ones come from the server as they are
        answer = route.fetch()
        document = answer.json()
        if not answers:
            for solve in document["items"]:
                if solve["id"] == site.solve_id:
                    solve.update(status="running", progress=0.4, total_time_s=None)
        answers.append(document)
        route.fulfill(response=answer, json=document)

    page.route("**/api/v1/solves?limit=*", first_as_running)
    page.goto("/")
    row = page.locator(".recent-solves tr", has_text=f"Solve {site.solve_id}")
    row.filter(has_text="40 %").wait_for()
    row.filter(has_text="Done").wait_for(timeout=60_000)  # redrawn, without a reload
    assert len(answers) >= 2
    solve = _solve(site)
    minutes, seconds = divmod(round(solve["total_time_s"]), 60)
    assert f"{minutes}:{seconds:02d}" in row.inner_text()


def test_adding_an_athlete_shows_each_refusal_next_to_its_field(coach_page, site: Site):
    page = coach_page
    page.goto("/")
    wait_until_drawn(page)
    form = page.locator("form", has=page.get_by_role("button", name="Add athlete"))
    # An empty name: request validation, errors[].loc = ["body", "name"].
    form.get_by_label("CP (W)").fill("300")
    form.get_by_label("AWC (J)").fill("15000")
    form.get_by_role("button", name="Add athlete").click()
    name_group = form.locator("[data-field=name]")
    name_group.locator(".error-message").wait_for()
    assert "at least 1 character" in name_group.locator(".error-message").inner_text()
    assert "There is a problem" in page.locator(".error-summary").inner_text()
    # CP in kW by mistake: a profile problem with only a detail, which names cp_w. 0.3 W is
    # outside 50–700 W (backend/pacinglab/ranges.py).
    form.get_by_label("Name").fill("Rider in the browser")
    form.get_by_label("CP (W)").fill("0.3")
    form.get_by_role("button", name="Add athlete").click()
    cp_error = form.locator("[data-field=cp_w] .error-message")
    cp_error.wait_for()
    assert "cp_w = 0.3 is outside 50–700 W" in cp_error.inner_text()
    assert name_group.locator(".error-message").is_hidden()
    assert page.locator(".error-summary").count() == 1
    screenshot(page, "home-add-athlete-error")
    form.get_by_label("CP (W)").fill("300")
    form.get_by_role("button", name="Add athlete").click()
    page.get_by_role("heading", name="Rider in the browser").wait_for()
    assert re.search(r"/athletes/\d+$", page.url)
    profile = page.locator("section", has=page.get_by_role("heading", name="Profile", exact=True))
    cp_row = profile.locator("tr", has_text="Critical power (CP)")
    assert "300 W" in cp_row.inner_text()
    assert "15,000 J" in profile.locator("tr", has_text="AWC").inner_text()
    # 70 kg is the profile's default mass (backend/pacinglab/athlete_profile.py).
    assert "70.0 kg" in profile.locator("tr", has_text="Rider mass").inner_text()


def test_the_athlete_page_shows_the_profile_and_saves_an_edit(coach_page, site: Site):
    page = coach_page
    page.goto("/")
    wait_until_drawn(page)
    page.get_by_role("link", name="Subject 14 (Table II)").click()
    page.get_by_role("heading", name="Profile", exact=True).wait_for()
    profile = page.locator("section", has=page.get_by_role("heading", name="Profile", exact=True))
    # Table II of the paper, subject 14: CP 242 W, AWC 7841 J, alpha 0.0441 1/s.
    assert "242 W" in profile.locator("tr", has_text="Critical power (CP)").inner_text()
    assert "7,841 J" in profile.locator("tr", has_text="AWC").inner_text()
    assert "0.0441 1/s" in profile.locator("tr", has_text="alpha").first.inner_text()
    assert "entered by hand" in profile.locator("tr", has_text="Critical power (CP)").inner_text()
    # The seed gives no bike mass, CdA or Crr: each shows the profile's default
    # (backend/pacinglab/athlete_profile.py: 8 kg, 0.32 m², 0.004) and says it is the default.
    for label, shown in (("Bike mass", "8.0 kg"), ("CdA", "0.320 m²"), ("Crr", "0.0040")):
        row = profile.locator("tr", has_text=label).inner_text()
        assert shown in row and "default" in row and "by hand" not in row, row
    # The seed gives no gas-exchange threshold: a value never set says so, not "by hand".
    p_get_row = profile.locator("tr", has_text="P_GET").inner_text()
    assert "not set" in p_get_row and "by hand" not in p_get_row
    assert page.get_by_label("Test kind").input_value() == "3mt"
    assert page.get_by_role("button", name="Upload").is_visible()
    screenshot(page, "athlete")
    page.get_by_text("Edit the profile").click()
    page.get_by_label("Rider mass (kg)").fill("64")
    page.get_by_role("button", name="Save profile").click()
    page.locator("tr", has_text="Rider mass").filter(has_text="64.0 kg").wait_for()


def test_an_uploaded_3mt_shows_its_fitted_cp_and_applies_to_the_profile(
    coach_page, site: Site, tmp_path
):
    page = coach_page
    time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=11)
    recording = write_csv(tmp_path / "3mt.csv", time_s, power_w)
    page.goto(f"/athletes/{site.athlete_id}")
    wait_until_drawn(page)
    page.get_by_label("Recordings").set_input_files(recording)
    page.get_by_role("button", name="Upload").click()
    page.get_by_role("heading", name="Fitted values").wait_for()
    test_id = int(page.url.rsplit("/", 1)[1])
    test = httpx.get(
        f"{site.base_url}/api/v1/tests/{test_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    fitted = page.locator(".fitted").inner_text()
    assert f"{test['fit']['cp_w']:.0f} W" in fitted
    assert f"{test['fit']['awc_j'] / 1000:.1f} kJ" in fitted
    # docs/calibration.md: on synthetic 3MTs of subject 14 the fit's CP is off by 0.54 W on
    # average; 2 W leaves room for this one seed.
    assert abs(test["fit"]["cp_w"] - CP_W) < 2.0
    # Fig. 5: each second of the fade, and the fitted line
    page.locator(".chart-fit .main-svg").first.wait_for()
    drawn = page.evaluate("document.querySelector('.chart-fit').data.map(t => t.x.length)")
    assert drawn == [len(test["result"]["energy_power"]["w_j"]), 2]
    screenshot(page, "test")
    page.get_by_role("button", name="Apply to profile").click()
    page.get_by_text("Applied to the profile").wait_for()
    page.get_by_role("link", name=re.compile("profile$")).click()
    cp_row = page.locator("tr", has_text="Critical power (CP)")
    cp_row.wait_for()
    assert f"{test['fit']['cp_w']:.0f} W" in cp_row.inner_text()
    assert f"lab test test {test_id}" in cp_row.inner_text()


def _uploaded_test(site: Site, path, kind: str) -> dict:
    """Upload a recording through the API and wait for its analysis to end."""
    headers = {"Authorization": f"Bearer {site.token}"}
    answer = httpx.post(
        f"{site.base_url}/api/v1/athletes/{site.athlete_id}/tests",
        files={"file": (path.name, path.read_bytes(), "text/csv")},
        data={"kind": kind},
        headers=headers,
    )
    assert answer.status_code == 202, answer.text
    for _ in range(600):
        test = httpx.get(f"{site.base_url}/api/v1/tests/{answer.json()['id']}", headers=headers)
        if test.json()["status"] in ("done", "failed"):
            return test.json()
        time.sleep(0.1)
    raise AssertionError(f"lab test {answer.json()['id']} is still {test.json()['status']}")


def test_interval_tests_draw_the_recovery_model(coach_page, site: Site, tmp_path):
    # two interval tests of subject 14 (a = 0.0772, b = 222.5 W) at two recovery powers
    done = []
    for seed, (power_w, recovery_s) in enumerate(((0.0, 120), (150.0, 240))):
        time_s, power = synthetic_interval_test(
            CP_W, AWC_J, ALPHA_PER_S, 0.0772, 222.5,
            recovery_power_w=power_w, recovery_s=recovery_s, seed=seed,
        )  # fmt: skip
        path = write_csv(tmp_path / f"interval-{seed}.csv", time_s, power)
        done.append(_uploaded_test(site, path, "interval"))
    assert done[-1]["status"] == "done", done[-1]["error"]
    page = coach_page
    page.goto(f"/tests/{done[-1]['id']}")
    page.locator(".chart-fit .main-svg").first.wait_for()
    drawn = page.evaluate("document.querySelector('.chart-fit').data.map(t => t.x.length)")
    assert drawn == [2, 2]  # a point per recovery power, and the line of Eq. (4)
    screenshot(page, "test-interval")


def test_a_failed_test_is_retried_then_deleted(coach_page, site: Site, tmp_path):
    # a steady ride uploaded as a 3MT: no fade, so the fit refuses it
    time_s = np.arange(600.0)
    path = write_csv(tmp_path / "steady.csv", time_s, np.full(time_s.size, 200.0))
    failed = _uploaded_test(site, path, "3mt")
    assert failed["status"] == "failed"
    page = coach_page
    page.goto(f"/tests/{failed['id']}")
    retry = page.get_by_role("button", name="Retry the analysis")
    with page.expect_response(lambda r: r.url.endswith(f"/tests/{failed['id']}/retry")) as asked:
        retry.click()
    assert asked.value.status == 202
    page.get_by_role("button", name="Retry the analysis").wait_for()  # it fails again
    page.once("dialog", lambda dialog: dialog.accept())
    page.get_by_role("button", name="Delete this test").click()
    page.wait_for_url(f"**/athletes/{site.athlete_id}")
    gone = httpx.get(
        f"{site.base_url}/api/v1/tests/{failed['id']}",
        headers={"Authorization": f"Bearer {site.token}"},
    )
    assert gone.status_code == 404


def test_recordings_dropped_on_the_upload_form_become_one_test_each(
    coach_page, site: Site, tmp_path
):
    page = coach_page
    recordings = {}
    for seed in (21, 22):
        time_s, power_w = synthetic_three_minute_test(CP_W, AWC_J, ALPHA_PER_S, seed=seed)
        written = write_csv(tmp_path / f"{seed}.csv", time_s, power_w)
        recordings[f"dropped-{seed}.csv"] = written.read_text()
    page.goto(f"/athletes/{site.athlete_id}")
    wait_until_drawn(page)
    dropped = page.evaluate_handle(
        """files => {
            const transfer = new DataTransfer();
            for (const [name, text] of Object.entries(files)) {
                transfer.items.add(new File([text], name, { type: "text/csv" }));
            }
            return transfer;
        }""",
        recordings,
    )
    page.locator(".drop-zone").dispatch_event("drop", {"dataTransfer": dropped})
    page.get_by_role("button", name="Upload").click()
    tests = page.locator("section", has=page.get_by_role("heading", name="Lab tests"))
    for name in recordings:
        tests.locator("tr", has_text=name).wait_for()


def test_an_uploaded_course_opens_on_its_profile(coach_page, site: Site, tmp_path):
    page = coach_page
    # 6 km climbing 120 m at 2 % and back down: 120 m of climbing, a 2 % steepest grade.
    course = tmp_path / "out-and-back.csv"
    course.write_text("distance_m,elevation_m\n0,100\n3000,160\n6000,220\n9000,160\n12000,100\n")
    page.goto("/courses")
    wait_until_drawn(page)
    page.get_by_label("Course file").set_input_files(course)
    page.get_by_label("Name (optional)").fill("Out and back")
    page.get_by_role("button", name="Upload course").click()
    page.get_by_role("heading", name="Out and back").wait_for()
    page.locator(".chart-elevation .main-svg").first.wait_for()
    course_id = int(page.url.rsplit("/", 1)[1])
    stored = httpx.get(
        f"{site.base_url}/api/v1/courses/{course_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    facts = page.locator(".facts").inner_text()
    assert "12.00 km" in facts
    assert f"{stored['climbing_m']:.0f} m" in facts
    # The default 50 m smoothing rounds the two summits off: a metre or two of the 120 m.
    assert 117.0 < stored["climbing_m"] <= 120.0


def test_a_course_is_renamed_and_deleted_but_not_while_solves_use_it(coach_page, site: Site):
    page = coach_page
    # the demo course carries the seeded solve: its delete is refused, with the reason
    page.goto(f"/courses/{site.course_id}")
    page.once("dialog", lambda dialog: dialog.accept())
    page.get_by_role("button", name="Delete this course").click()
    refused = page.locator(".manage .problem-detail")
    refused.wait_for()
    # in the user's words: what to do, and where, not an API route
    said = refused.inner_text()
    assert "Demo rolling 20 km is used by " in said
    assert "delete that solve first" in said or "delete those solves first" in said
    assert "each solve's page has a Delete button" in said and "/solves" not in said
    headers = {"Authorization": f"Bearer {site.token}"}
    made = httpx.post(
        f"{site.base_url}/api/v1/courses",
        files={
            "file": ("flat.csv", b"distance_m,elevation_m\n0,10\n1000,10\n2000,12\n", "text/csv")
        },
        data={"name": "To be renamed"},
        headers=headers,
    )
    assert made.status_code == 201, made.text
    course_id = made.json()["id"]
    page.goto(f"/courses/{course_id}")
    page.get_by_role("textbox", name="Name").fill("Renamed in the browser")
    page.get_by_role("button", name="Rename").click()
    page.get_by_role("heading", name="Renamed in the browser", level=1).wait_for()
    read = httpx.get(f"{site.base_url}/api/v1/courses/{course_id}", headers=headers)
    assert read.json()["name"] == "Renamed in the browser"
    page.get_by_role("textbox", name="Name").fill("")
    page.get_by_role("button", name="Rename").click()
    page.locator('[data-field="name"] .error-message').wait_for()
    page.once("dialog", lambda dialog: dialog.accept())
    page.get_by_role("button", name="Delete this course").click()
    page.wait_for_url("**/courses")
    gone = httpx.get(f"{site.base_url}/api/v1/courses/{course_id}", headers=headers)
    assert gone.status_code == 404


def test_a_course_shows_its_profile_coloured_by_grade(coach_page, site: Site):
    page = coach_page
    page.goto("/")
    wait_until_drawn(page)
    page.get_by_role("link", name="Demo rolling 20 km").click()
    page.get_by_role("heading", name="Elevation").wait_for()
    page.locator(".chart-elevation .main-svg").first.wait_for()
    facts = page.locator(".facts").inner_text()
    # The demo course (backend/pacinglab/seed.py): 20 km of sine hills, 516 m of climbing.
    assert "20.00 km" in facts
    assert "516 m" in facts
    course = httpx.get(
        f"{site.base_url}/api/v1/courses/{site.course_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    drawn = page.evaluate("document.querySelector('.chart-elevation').data.map(t => t.x.length)")
    # the area and the grade colours of the cleaned profile, and the file's own points
    assert drawn == [course["points"], course["points"], len(course["raw_distance_m"])]
    screenshot(page, "course")


def _solve(site: Site) -> dict:
    return httpx.get(
        f"{site.base_url}/api/v1/solves/{site.solve_id}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()


def test_a_done_solve_draws_its_charts_strategies_and_km_table(coach_page, site: Site):
    page = coach_page
    page.goto(f"/solves/{site.solve_id}")
    finish = page.locator(".finish-time")
    finish.wait_for(timeout=60_000)
    solve = _solve(site)
    minutes, seconds = divmod(round(solve["result"]["total_time_s"]), 60)
    assert finish.inner_text() == f"{minutes}:{seconds:02d}"
    low, high = (divmod(round(x), 60) for x in solve["result"]["finish_band_s"])
    band = page.locator(".finish-band").inner_text()
    assert band.strip() == f"({low[0]}:{low[1]:02d}–{high[0]}:{high[1]:02d})"
    page.locator(".chart-stack .main-svg").first.wait_for(timeout=60_000)
    traces = page.evaluate(
        "document.querySelector('.chart-stack').data.map(t => [t.yaxis, t.name, t.x.length])"
    )
    steps = len(solve["result"]["power_w"])
    lengths = {(axis, name): length for axis, name, length in traces}
    assert lengths[("y", "Elevation")] == 801  # the demo course's 801 points
    assert lengths[("y2", "Optimal power")] == steps + 1
    assert lengths[("y3", "Speed")] == lengths[("y4", "W' balance")] == steps + 1
    # the best constant power on the power, speed and W' panels, at its own points
    constant = [length for (axis, name), length in lengths.items() if name == "Best constant power"]
    assert [axis for axis, name in lengths if name == "Best constant power"] == ["y2", "y3", "y4"]
    assert len(set(constant)) == 1
    modes = {name for axis, name, _ in traces if axis == "y5"}
    assert "At CP" in modes and len(modes) == 5  # the legend names every mode
    # the strategies side by side: the optimum first, the best constant power behind it
    table = page.locator(".strategy-table")
    assert table.locator("thead th").all_inner_texts() == ["Optimal", "Best constant power"]
    finish_row = table.locator("tbody tr").first.locator("td").all_inner_texts()
    assert finish_row[0] == f"{minutes}:{seconds:02d}"
    assert re.fullmatch(r"\d+:\d\d", finish_row[1])
    # 20 km: one row per kilometre
    assert page.locator(".km-table tbody tr").count() == 20
    screenshot(page, "solve")


def test_the_plan_downloads_in_each_format_the_solve_offers(coach_page, site: Site):
    page = coach_page
    page.goto(f"/solves/{site.solve_id}")
    page.locator(".downloads a").first.wait_for(timeout=60_000)
    # the demo course has no positions: FIT course and GPX are shown without a link
    # (tests/browser/test_athlete_tools.py)
    assert page.locator(".downloads a").all_inner_texts() == [
        "CSV", "JSON", "Segments CSV", "Segments JSON", "FIT workout",
        "ZWO (Zwift)", "ERG", "MRC", "Printable sheet (HTML)", "Top-tube strip (HTML)",
    ]  # fmt: skip
    # each says which device takes it
    items = page.locator(".download-list li").all_inner_texts()
    assert "FIT workout — Garmin Edge (as a workout), Wahoo, Hammerhead" in items
    assert "ZWO (Zwift) — Zwift" in items
    assert "Printable sheet (HTML) — paper: the race card, to print" in items
    with page.expect_download() as download:
        page.get_by_role("link", name="CSV", exact=True).click()
    header = download.value.path().read_text().splitlines()[0]
    assert header == "distance_m,power_w,speed_mps,time_s,w_j,mode"
    # saved under the athlete's and the course's names, as given (filename*)
    assert download.value.suggested_filename == "Subject 14 (Table II)_Demo rolling 20 km_steps.csv"
    with page.expect_download() as download:
        page.get_by_role("link", name="Segments CSV", exact=True).click()
    header = download.value.path().read_text().splitlines()[0]
    assert header == (
        "start_m,end_m,power_w,power_low_w,power_high_w,speed_mps,end_time_s,cue,freewheel_m"
    )


def _self_paced_ride(tmp_path) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """The demo athlete on the demo course as many ride it: 300 W for the first 2 km, then
    235 W, simulated: its finish time, and its recording once a second with distance."""
    course = read_course(_written(tmp_path / "demo.csv", demo_course_csv()))
    profile = parse_athlete(SUBJECT_14_PROFILE)
    plan = PowerPlan(
        distance_m=np.array([0.0, 2_000.0, course.distance_m[-1]]),
        power_w=np.array([300.0, 235.0]),
    )
    ridden = simulate(course, rider_of(profile), physiology_of(profile), plan)
    time_s = np.arange(0.0, np.ceil(ridden.time_s[-1]) + 1.0)
    distance_m = np.interp(time_s, ridden.time_s, ridden.distance_m)
    power_w = np.where(distance_m < 2_000.0, 300.0, 235.0)
    return float(ridden.time_s[-1]), time_s, distance_m, power_w


def _written(path, data: bytes):
    path.write_bytes(data)
    return path


def test_choosing_rides_while_the_page_draws_ends_on_the_last(coach_page, site: Site, tmp_path):
    """Each choice of ride supersedes an analysis still loading or drawing: the page ends on
    the last choice, and no earlier call draws into its view (the page fixture fails on any
    console error, as an earlier call reading the later view's comparison wrote one)."""
    ride = tmp_path / "ride.csv"
    _, time_s, distance_m, power_w = _self_paced_ride(tmp_path)
    write_csv(ride, time_s, power_w, distance_m=distance_m)
    uploaded = httpx.post(
        f"{site.base_url}/api/v1/athletes/{site.athlete_id}/tests",
        files={"file": ("ride.csv", ride.read_bytes(), "text/csv")},
        data={"kind": "ride"},
        headers={"Authorization": f"Bearer {site.token}"},
    )
    assert uploaded.status_code == 202, uploaded.text
    ride_id = str(uploaded.json()["id"])
    page = coach_page
    page.goto(f"/solves/{site.solve_id}")
    choice = page.get_by_label("Self-paced ride to compare")
    choice.wait_for(timeout=60_000)
    for value in (ride_id, "", ride_id, "", ride_id):
        choice.select_option(value)
    page.locator(".chart-lost .main-svg").first.wait_for(timeout=60_000)
    page.wait_for_timeout(1_000)  # the earlier calls have ended by now
    heads = page.locator(".strategy-table thead th").all_inner_texts()
    assert heads == ["Optimal", "Best constant power", "Self-paced ride"]
    assert page.locator(".strategies .strategy-table").count() == 1
    assert page.locator(".chart-lost").count() == 1


def test_a_chosen_ride_is_compared_with_the_optimum_per_km(coach_page, site: Site, tmp_path):
    ride = tmp_path / "ride.csv"
    finish_s, time_s, distance_m, power_w = _self_paced_ride(tmp_path)
    write_csv(ride, time_s, power_w, distance_m=distance_m)
    uploaded = httpx.post(
        f"{site.base_url}/api/v1/athletes/{site.athlete_id}/tests",
        files={"file": ("ride.csv", ride.read_bytes(), "text/csv")},
        data={"kind": "ride"},
        headers={"Authorization": f"Bearer {site.token}"},
    )
    assert uploaded.status_code == 202, uploaded.text
    page = coach_page
    page.goto(f"/solves/{site.solve_id}")
    page.locator(".strategy-table").wait_for(timeout=60_000)
    page.get_by_label("Self-paced ride to compare").select_option(str(uploaded.json()["id"]))
    page.locator(".chart-lost .main-svg").first.wait_for(timeout=60_000)
    heads = page.locator(".strategy-table thead th").all_inner_texts()
    assert heads == ["Optimal", "Best constant power", "Self-paced ride"]
    # the ride's clock stops at its first once-a-second sample on the finish line
    minutes, seconds = divmod(int(np.ceil(finish_s)), 60)
    ridden = page.locator(".strategy-table tbody tr").first.locator("td").nth(2).inner_text()
    assert ridden == f"{minutes}:{seconds:02d}"
    lost = page.evaluate("document.querySelector('.chart-lost').data[0].y.length")
    assert lost == 20
    traces = page.evaluate(
        "document.querySelector('.chart-stack').data.map(t => [t.yaxis, t.name, t.showlegend])"
    )
    ride_traces = [(axis, legend) for axis, name, legend in traces if name == "Self-paced ride"]
    assert ride_traces == [("y2", True), ("y3", False), ("y4", False)]  # one legend entry
    # 300 W over the first 2 km, 58 W above CP for some 4 minutes, takes about 14 kJ from a
    # 7.8 kJ tank, more than 235 W after it wins back: the ride finishes below empty, and
    # the page says so with the number the API gives
    ridden_strategy = httpx.get(
        f"{site.base_url}/api/v1/solves/{site.solve_id}/strategies",
        params={"ride_test_id": uploaded.json()["id"]},
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()["strategies"][-1]
    assert ridden_strategy["w_finish_j"] < 0
    warnings = page.locator(".strategies .warning-text").all_inner_texts()
    assert warnings == ridden_strategy["warnings"]
    assert f"finishes at {ridden_strategy['w_finish_j'] / 1000:.1f} kJ" in warnings[0]
    # the paper's Fig. 10 numbers, as the API computes them (backend/pacinglab/analysis)
    compared = httpx.get(
        f"{site.base_url}/api/v1/solves/{site.solve_id}/compare",
        params={"ride_test_id": uploaded.json()["id"]},
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    fig10 = page.locator(".fig10-table")
    lost_row = fig10.locator("tr", has_text="Time lost per km").inner_text()
    assert f"{compared['mean_time_lost_per_km_s']:.1f} s" in lost_row
    w_row = fig10.locator("tr", has_text="W' left at the finish").locator("td").all_inner_texts()
    assert w_row == [f"{w / 1000:.1f} kJ" for w in compared["w_left_j"]]
    assert float(w_row[1].split()[0]) < 0  # the ride's tank below empty, as the warning says
    # the plan against the race: one row and one bar per segment of the API's comparison,
    # each row's target, ridden power and seconds as the API has them
    page.locator(".chart-segments .main-svg").first.wait_for(timeout=60_000)
    splits = compared["segments"]
    bars = page.evaluate("document.querySelector('.chart-segments').data[0].y")
    assert bars == pytest.approx([split["time_lost_s"] for split in splits])
    rows = page.locator(".segments-table tbody tr")
    assert rows.count() == len(splits)
    for n, split in enumerate(splits):
        cells = rows.nth(n).locator("td").all_inner_texts()
        assert cells[1] == f"{split['target_w']:.0f} W"
        assert cells[2] == f"{split['ridden_power_w']:.0f} W"
        way = "lost" if split["time_lost_s"] >= 0 else "gained"
        assert cells[5] == f"{way} {abs(split['time_lost_s']):.1f} s"
    screenshot(page, "solve-ride")


def test_a_new_solve_shows_a_refused_option_next_to_its_field(coach_page, site: Site):
    page = coach_page
    page.goto("/solves/new")
    page.get_by_label("Athlete").select_option(label="Subject 14 (Table II)")
    page.get_by_label("Start speed (m/s)").fill("50")
    page.get_by_label("Air temperature (°C)").fill("20")
    page.get_by_role("button", name="Start the solve").click()
    message = page.locator('[data-field="v0_mps"] .error-message')
    message.wait_for()
    assert "v0_mps" in message.inner_text() and "30" in message.inner_text()
    screenshot(page, "new-solve-error")
    page.get_by_label("Start speed (m/s)").fill("5")
    page.get_by_label("Race date (optional)").fill("2027-05-16")
    page.get_by_role("button", name="Start the solve").click()
    page.wait_for_url(re.compile(r"/solves/\d+$"))
    page.locator("h1", has_text="Subject 14 (Table II) on ").wait_for()
    solve = httpx.get(
        f"{site.base_url}/api/v1/solves/{page.url.rsplit('/', 1)[1]}",
        headers={"Authorization": f"Bearer {site.token}"},
    ).json()
    assert solve["race_date"] == "2027-05-16"  # the date the form gave, for its race card


def test_the_password_changes_with_the_current_one_then_signing_out_everywhere(page, site: Site):
    first = session_cookies(site, ACCOUNT_EMAIL, OTHER_PASSWORD)
    page.context.add_cookies(session_cookies(site, ACCOUNT_EMAIL, OTHER_PASSWORD))
    page.goto("/account")
    page.get_by_role("heading", name="Change the password").wait_for()
    form = page.locator("form").filter(has=page.get_by_role("button", name="Change the password"))
    form.get_by_label("Current password").fill("not the password")
    form.get_by_label("New password").fill("a brand new passphrase")
    form.get_by_role("button", name="Change the password").click()
    message = form.locator('[data-field="current_password"] .error-message')
    message.wait_for()
    assert "current password is not right" in message.inner_text()
    screenshot(page, "account-error")
    form.get_by_label("Current password").fill(OTHER_PASSWORD)
    form.get_by_role("button", name="Change the password").click()
    page.get_by_text("Your password is changed").wait_for()
    # the other sign-in has ended; this browser is still signed in
    me = f"{site.base_url}/api/v1/users/me"
    assert httpx.get(me, cookies={c["name"]: c["value"] for c in first}).status_code == 401
    second = page.context.cookies()
    page.reload()
    page.get_by_role("heading", name="Sign out everywhere").wait_for()
    screenshot(page, "account")
    page.get_by_role("button", name="Sign out everywhere").click()
    page.get_by_role("button", name="Sign in").wait_for()
    # this browser's session has ended on the server too, not only lost its cookie
    assert httpx.get(me, cookies={c["name"]: c["value"] for c in second}).status_code == 401


def test_an_invitation_link_makes_the_athletes_account_and_signs_them_in(page, site: Site):
    bearer = {"Authorization": f"Bearer {site.token}"}
    athlete = httpx.post(
        f"{site.base_url}/api/v1/athletes",
        json={"name": "Invited rider", "profile": {"cp_w": 250.0, "awc_j": 15000.0}},
        headers=bearer,
    ).json()
    invited = httpx.post(
        f"{site.base_url}/api/v1/athletes/{athlete['id']}/invitations",
        json={"email": "invited.rider@example.org"},
        headers=bearer,
    )
    assert invited.status_code == 201, invited.text
    page.goto(invited.json()["url"])
    page.get_by_role("heading", name="Your invitation").wait_for()
    screenshot(page, "invitation")
    page.get_by_label("Choose a password").fill("qwertyuiop")
    page.get_by_role("button", name="Make my account").click()
    message = page.locator('[data-field="password"] .error-message')
    message.wait_for()
    assert "most commonly used passwords" in message.inner_text()
    page.get_by_label("Choose a password").fill("saddle chain summit dawn")
    page.get_by_role("button", name="Make my account").click()
    page.get_by_role("link", name="Invited rider").wait_for()
    assert page.url == f"{site.base_url}/"
    assert page.get_by_text("invited.rider@example.org").is_visible()


def test_another_coachs_athlete_and_an_unknown_path_show_not_found(coach_page, site: Site):
    page = coach_page
    page.goto(f"/athletes/{site.other_athlete_id}")
    page.get_by_role("heading", name="Page not found").wait_for()
    assert f"no athlete {site.other_athlete_id}" in page.locator("main").inner_text()
    screenshot(page, "not-found")
    response = page.goto("/no/such/page")
    assert response.status == 404
    page.get_by_role("heading", name="Page not found").wait_for()


def test_an_athlete_user_sees_their_own_athlete_and_not_found_for_another(page, site: Site):
    page.context.add_cookies(session_cookies(site, RIDER_EMAIL, OTHER_PASSWORD))
    page.goto("/")
    wait_until_drawn(page)
    assert page.get_by_role("heading", name="Your profile").is_visible()
    assert page.get_by_role("link", name="Another coach's athlete").is_visible()
    assert page.get_by_role("button", name="Add athlete").count() == 0
    assert page.get_by_role("button", name="Upload course").count() == 0
    page.get_by_role("link", name="Another coach's athlete").click()
    page.get_by_role("heading", name="Profile", exact=True).wait_for()
    assert page.get_by_role("button", name="Upload").count() == 0
    assert page.get_by_text("Edit the profile").count() == 0
    page.goto(f"/athletes/{site.athlete_id}")
    page.get_by_role("heading", name="Page not found").wait_for()


def test_nothing_scrolls_sideways_at_375_px(coach_page, site: Site):
    page = coach_page
    page.set_viewport_size(PHONE)
    for path in (
        "/",
        f"/athletes/{site.athlete_id}",
        "/courses",
        f"/courses/{site.course_id}",
        "/solves/new",
        f"/solves/{site.solve_id}",
        "/account",
        "/nowhere",
    ):
        page.goto(path)
        wait_until_drawn(page)
        width = page.evaluate("document.documentElement.scrollWidth")
        assert width <= PHONE["width"], f"{path} is {width} px wide at {PHONE['width']} px"
    # nor does the per-km table hide a column behind its own scroll bar (the modes wrap)
    page.goto(f"/solves/{site.solve_id}")
    table = page.locator(".km-table")
    table.wait_for()
    hidden = table.evaluate("(el) => el.scrollWidth - el.parentElement.clientWidth")
    assert hidden <= 0, f"the per-km table runs {hidden} px past its box at {PHONE['width']} px"


def test_the_api_documentation_draws_from_local_files(page, site: Site):
    page.goto("/docs")
    page.get_by_text("PacingLab API").first.wait_for()
    page.locator(".opblock").first.wait_for()
    page.goto("/redoc")
    page.get_by_role("heading", name=re.compile("PacingLab API")).first.wait_for()


@pytest.mark.parametrize(
    "path",
    [
        p.replace("{athlete_id:int}", "1")
        .replace("{test_id:int}", "1")
        .replace("{course_id:int}", "1")
        .replace("{solve_id:int}", "1")
        .replace("{token}", "not-a-token")
        for p in DASHBOARD_PATHS
    ]
    + ["/docs", "/redoc", "/healthz", "/api/v1", "/static/css/app.css", "/nowhere"],
)
def test_every_answer_carries_the_security_headers(site: Site, path: str):
    answer = httpx.get(site.base_url + path)
    assert answer.headers["content-security-policy"] == CONTENT_SECURITY_POLICY
    assert answer.headers["x-content-type-options"] == "nosniff"
    assert answer.headers["referrer-policy"] == "no-referrer"
    assert "strict-transport-security" not in answer.headers  # development: plain HTTP
    assert "server" not in answer.headers
