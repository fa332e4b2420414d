"""Every plan format through `GET /solves/{id}/plan`, and the calibration tests through
`GET /athletes/{id}/protocols/{name}`: status, media type, file name, and the body read back
by an independent reader (Garmin's SDK, an XML parser, `csv`, `html.parser`)."""

from __future__ import annotations

import csv
import io
import xml.etree.ElementTree as ET
from html.parser import HTMLParser

import pytest
from garmin_fit_sdk import Decoder, Stream

from pacinglab.api.schemas import SegmentPlanRead
from pacinglab.jobs.runtime import Runtime

from support.api import SUBJECT_14, course_csv, make_person, wait_until
from support.course_rides import write_course
from support.readers import disposition_filename

API = "/api/v1"
LABELS = {
    "csv": "CSV",
    "json": "JSON",
    "segments-csv": "Segments CSV",
    "segments-json": "Segments JSON",
    "fit": "FIT workout",
    "fitcourse": "FIT course",
    "gpx": "GPX",
    "zwo": "ZWO (Zwift)",
    "erg": "ERG",
    "mrc": "MRC",
    "html": "Printable sheet (HTML)",
    "strip": "Top-tube strip (HTML)",
}
FILE_NAMES = {
    "csv": "steps.csv",
    "json": "steps.json",
    "segments-csv": "segments.csv",
    "segments-json": "segments.json",
    "fit": "workout.fit",
    "fitcourse": "course.fit",
    "gpx": "plan.gpx",
    "zwo": "plan.zwo",
    "erg": "plan.erg",
    "mrc": "plan.mrc",
    "html": "race-card.html",
    "strip": "strip.html",
}


def fit_messages(data: bytes) -> dict:
    decoder = Decoder(Stream.from_byte_array(bytearray(data)))
    assert decoder.is_fit() and decoder.check_integrity()
    messages, errors = Decoder(Stream.from_byte_array(bytearray(data))).read()
    assert errors == []
    return messages


class Rows(HTMLParser):
    """The number of table rows of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.rows = 0

    def handle_starttag(self, tag, attrs):
        self.rows += tag == "tr"


@pytest.fixture
def solved(client, runtime: Runtime, tmp_path):
    """A coach, an athlete (subject 14) and a done solve of the winding 5 km course."""
    headers = make_person(runtime, "coach@example.org").headers
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    path = write_course(tmp_path / "winding.geojson")
    course = client.post(
        f"{API}/courses",
        files={"file": ("winding.geojson", path.read_bytes(), "application/geo+json")},
        data={"name": "Winding 5 km"},
        headers=headers,
    )
    assert course.status_code == 201, course.text
    queued = client.post(
        f"{API}/solves",
        json={"athlete_id": athlete["id"], "course_id": course.json()["id"]},
        headers=headers,
    )
    done = wait_until(client, queued.headers["location"], headers)
    assert done["status"] == "done", done["error"]
    return {"headers": headers, "solve": done, "athlete": athlete}


def test_every_plan_format_downloads_and_reads_back(client, solved):
    headers, solve = solved["headers"], solved["solve"]
    listed = {entry["format"]: entry for entry in solve["plan_formats"]}
    assert list(listed) == list(LABELS)
    assert {name: entry["label"] for name, entry in listed.items()} == LABELS
    # which device takes which file, as the solve page shows it
    assert listed["fit"]["devices"] == "Garmin Edge (as a workout), Wahoo, Hammerhead"
    assert listed["fitcourse"]["devices"].startswith("Garmin Edge (as a course")
    assert listed["zwo"]["devices"] == "Zwift"
    for trainer in ("erg", "mrc"):
        assert listed[trainer]["devices"].startswith("TrainerRoad, GoldenCheetah, CompuTrainer")
    assert listed["html"]["devices"].startswith("paper: the race card")
    bodies = {}
    for name, entry in listed.items():
        answer = client.get(f"{API}/solves/{solve['id']}/plan?format={name}", headers=headers)
        assert answer.status_code == 200, (name, answer.text)
        assert answer.headers["content-type"].split(";")[0] == entry["media_type"], name
        # the athlete's and the course's names as ASCII slugs, and as given (RFC 6266)
        kind = FILE_NAMES[name]
        assert answer.headers["content-disposition"] == (
            f'attachment; filename="sub-14_winding-5-km_{kind}"; '
            f"filename*=UTF-8''Sub%2014_Winding%205%20km_{kind}"
        )
        bodies[name] = answer
    steps = len(solve["result"]["power_w"])
    # the steps: header and keys as before
    lines = bodies["csv"].text.splitlines()
    assert lines[0] == "distance_m,power_w,speed_mps,time_s,w_j,mode" and len(lines) == steps + 1
    assert list(bodies["json"].json()) == ["solve_id", "total_time_s", "steps"]
    # the segments: the table, and every other file has one step, waypoint or row per segment
    table = list(csv.DictReader(io.StringIO(bodies["segments-csv"].text)))
    document = bodies["segments-json"].json()
    assert [row["cue"] for row in table] == [row["cue"] for row in document["segments"]]
    count = len(table)
    assert 1 <= count <= 3  # 5 km: at most one segment per whole 1.6 km
    # the JSON's cost curve: the plans of up to 3 segments (the most on 5 km), this one's cost
    # among them; a plan within the limit, which cut it nowhere
    curve = {point["segments"]: point["seconds_lost"] for point in document["cost_curve"]}
    assert count in curve and max(curve) == 3
    assert curve[count] == document["cost"]["cost_s"]
    assert document["cost"]["limit_cuts"] == []
    assert SegmentPlanRead.model_validate(document).cost_curve[0].segments == min(curve)
    assert float(table[-1]["end_m"]) == pytest.approx(document["segments"][-1]["end_m"], abs=0.05)
    workout = fit_messages(bodies["fit"].content)
    assert len(workout["workout_step_mesgs"]) == count
    course = fit_messages(bodies["fitcourse"].content)
    assert course["file_id_mesgs"][0]["type"] == "course"
    # a course point per segment, named by its target, "265 W climb", in 15 characters
    *names, finish = [p["name"] for p in course["course_point_mesgs"]]
    total = round(solve["total_time_s"])
    assert finish == f"solve {total // 3600}:{total % 3600 // 60:02d}:{total % 60:02d}"
    assert [name.split(" W ")[0] for name in names] == [
        f"{float(row['power_w']):.0f}" for row in table
    ]
    assert max(len(name) for name in names) <= 15
    ns = {"g": "http://www.topografix.com/GPX/1/1"}
    assert len(ET.fromstring(bodies["gpx"].content).findall("g:wpt", ns)) == count
    zwo = ET.fromstring(bodies["zwo"].content)
    trainer_steps = zwo.find("workout").findall("SteadyState")
    assert 1 <= len(trainer_steps) <= count  # segments under 30 s merged
    assert min(float(step.get("Duration")) for step in trainer_steps) >= 30.0
    assert "FTP = CP = 242 W" in zwo.findtext("description")
    for name in ("zwo", "mrc"):
        assert bodies[name].headers["pacinglab-ftp"] == "FTP = CP = 242 W"
    assert "pacinglab-ftp" not in bodies["erg"].headers
    assert "MINUTES WATTS" in bodies["erg"].text and "MINUTES PERCENT" in bodies["mrc"].text
    rows = Rows()
    rows.feed(bodies["html"].text)
    assert rows.rows == count + 1  # the head and one row per segment
    assert "<h1>Sub 14 · Winding 5 km</h1>" in bodies["html"].text
    strip = Rows()
    strip.feed(bodies["strip"].text)
    assert strip.rows == count + 1  # up to 15 segments: one strip, its head and a row each
    # the same request twice: the same bytes (the FIT files are dated by the solve's finish)
    again = client.get(f"{API}/solves/{solve['id']}/plan?format=fit", headers=headers)
    assert again.content == bodies["fit"].content


def test_segments_bounds_the_plan_and_is_refused_where_it_makes_no_sense(client, solved):
    headers, solve_id = solved["headers"], solved["solve"]["id"]
    url = f"{API}/solves/{solve_id}/plan"
    three = client.get(f"{url}?format=segments-json&segments=3", headers=headers)
    assert three.status_code == 200
    assert 1 <= len(three.json()["segments"]) <= 3
    for query, expected in (
        ("format=segments-csv&segments=0", "greater than or equal to 1"),
        ("format=zwo&segments=101", "less than or equal to 100"),
        ("format=zwo&segments=many", "valid integer"),
        ("format=csv&segments=5", "which segments does not change"),
        ("format=pdf", "Input should be"),
    ):
        answer = client.get(f"{url}?{query}", headers=headers)
        assert answer.status_code == 422, query
        assert answer.headers["content-type"] == "application/problem+json"
        assert expected in answer.text, (query, answer.text)


def test_a_course_without_positions_has_no_gpx_or_fit_course(client, runtime: Runtime):
    headers = make_person(runtime, "coach@example.org").headers
    athlete = client.post(
        f"{API}/athletes", json={"name": "Sub 14", "profile": SUBJECT_14}, headers=headers
    ).json()
    course = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": "Hill 2 km"},
        headers=headers,
    ).json()
    queued = client.post(
        f"{API}/solves", json={"athlete_id": athlete["id"], "course_id": course["id"]},
        headers=headers,
    )  # fmt: skip
    done = wait_until(client, queued.headers["location"], headers)
    for name in ("gpx", "fitcourse"):
        answer = client.get(f"{API}/solves/{done['id']}/plan?format={name}", headers=headers)
        assert answer.status_code == 422
        assert "has no positions" in answer.json()["detail"]
    # the sheet needs only the elevations
    sheet = client.get(f"{API}/solves/{done['id']}/plan?format=html", headers=headers)
    assert sheet.status_code == 200 and "<svg" in sheet.text


def test_the_protocols_of_an_athlete(client, solved, runtime: Runtime):
    headers, athlete_id = solved["headers"], solved["athlete"]["id"]
    url = f"{API}/athletes/{athlete_id}/protocols"
    test = client.get(f"{url}/3mt?format=fit", headers=headers)
    assert test.status_code == 200
    assert test.headers["content-type"] == "application/vnd.ant.fit"
    # named for the athlete, "Sub 14", as the plans are: ASCII, and as given in filename*
    assert test.headers["content-disposition"] == (
        "attachment; filename=\"sub-14_3mt.fit\"; filename*=UTF-8''Sub%2014_3mt.fit"
    )
    # the workout's name in the 15 characters an Edge shows
    assert fit_messages(test.content)["workout_mesgs"][0]["wkt_name"] == "3-min all-out"
    steps = fit_messages(test.content)["workout_step_mesgs"]
    assert [s["duration_time"] for s in steps] == [600.0, 180.0, 300.0]
    assert "pacinglab-notes" not in test.headers
    ramp = client.get(f"{url}/ramp?format=erg", headers=headers)
    assert ramp.status_code == 200 and ramp.headers["content-type"].startswith("text/plain")
    # ERG continues the steps to 2·CP: 3 min at 100 W, 125 to 475 W, 5 min at 80 W
    assert "23.0 min" in ramp.text and "475.0" in ramp.text and "500.0" not in ramp.text
    # ERG and MRC cannot hold an all-out effort: refused at `format`, saying what to do
    for name in ("3mt", "interval"):
        erg = client.get(f"{url}/{name}?format=mrc", headers=headers)
        assert erg.status_code == 422, erg.text
        assert erg.json()["errors"][0]["loc"] == ["query", "format"]
        assert f"the {name} protocol cannot be written as mrc" in erg.json()["detail"]
        assert "ask for the fit or zwo format" in erg.json()["detail"]
    # no P_GET yet: the interval tests at 0.9·P_GET say how to set it
    refused = client.get(f"{url}/interval?format=zwo&recovery=0.9get", headers=headers)
    assert refused.status_code == 422
    assert refused.json()["errors"][0]["loc"] == ["query", "recovery"]
    assert "need the athlete's P_GET" in refused.json()["detail"]
    assert f"PATCH /athletes/{athlete_id}" in refused.json()["detail"]
    # at 80 W it needs none; 15 min there refill subject 14's tank (Table II's a and b):
    # (242 − 0.0772 × 80 − 222.5) W × 900 s = 11 991.6 J against 7841/2 = 3920.5 J at CP4
    full = client.get(f"{url}/interval?format=fit&recovery_min=15", headers=headers)
    assert full.status_code == 200, full.text
    notes = full.headers["pacinglab-notes"]
    assert notes.startswith("Warning: on the athlete's recovery model (P_adj = a*P + b = 228.7 W")
    assert "refills 12.0 kJ against the 3.9 kJ spent at CP4, full after 4.9 min" in notes
    description = fit_messages(full.content)["workout_mesgs"][0]["wkt_description"]
    assert description.startswith(f"35.0 min. {notes}")
    short = client.get(f"{url}/interval?format=fit&recovery_min=2", headers=headers)
    assert short.status_code == 200 and "pacinglab-notes" not in short.headers
    changed = client.patch(f"{API}/athletes/{athlete_id}", json={"p_get_w": 180}, headers=headers)
    assert changed.status_code == 200, changed.text
    assert changed.json()["profile"]["p_get_w"] == 180.0
    interval = client.get(
        f"{url}/interval?format=zwo&recovery=midway&recovery_min=6", headers=headers
    )
    assert interval.status_code == 200, interval.text
    assert interval.headers["content-type"].startswith("application/xml")
    assert interval.headers["pacinglab-ftp"] == "FTP = CP = 242 W"
    assert interval.headers["content-disposition"] == (
        'attachment; filename="sub-14_interval-midway-6min.zwo"; '
        "filename*=UTF-8''Sub%2014_interval-midway-6min.zwo"
    )
    workout = list(ET.fromstring(interval.content).find("workout"))
    assert [float(s.get("Duration")) for s in workout] == [600.0, 120.0, 360.0, 180.0, 300.0]
    # midway between P_GET 180 W and CP 242 W: 211 W, as a fraction of FTP = CP
    assert float(workout[2].get("Power")) == pytest.approx(211.0 / 242.0, abs=5e-5)
    for path, expected in (
        ("vo2max?format=fit", "Input should be '3mt', 'interval' or 'ramp'"),
        ("3mt?format=pdf", "Input should be 'fit', 'zwo', 'erg' or 'mrc'"),
        ("interval?format=fit&recovery_min=5", "recovery durations: 2, 6, 15 min"),
    ):
        answer = client.get(f"{url}/{path}", headers=headers)
        assert answer.status_code == 422, path
        assert expected in answer.text, answer.text
    other = make_person(runtime, "other@example.org").headers
    assert client.get(f"{url}/3mt?format=fit", headers=other).status_code == 404


@pytest.mark.parametrize(
    ("name", "ascii_name", "encoded"),
    [
        # accents dropped in filename, kept in filename* (UTF-8: ë C3 AB, û C3 BB, é C3 A9)
        ("Zoë Brûlé", "zoe-brule", "Zo%C3%AB%20Br%C3%BBl%C3%A9"),
        # no ASCII letter left: "athlete" in filename, the name in filename* (李 E6 9D 8E,
        # 娜 E5 A8 9C)
        ("李娜", "athlete", "%E6%9D%8E%E5%A8%9C"),
    ],
)
def test_a_protocol_download_carries_the_athletes_name_as_given(
    client, runtime: Runtime, name, ascii_name, encoded
):
    headers = make_person(runtime, "coach@example.org").headers
    created = client.post(
        f"{API}/athletes", json={"name": name, "profile": SUBJECT_14}, headers=headers
    )
    assert created.status_code == 201, created.text
    url = f"{API}/athletes/{created.json()['id']}/protocols"
    for path, kind in (
        ("3mt?format=fit", "3mt.fit"),
        ("interval?format=zwo&recovery=80w&recovery_min=15", "interval-80w-15min.zwo"),
        ("ramp?format=erg", "ramp.erg"),
    ):
        answer = client.get(f"{url}/{path}", headers=headers)
        assert answer.status_code == 200, answer.text
        assert answer.headers["content-disposition"] == (
            f"attachment; filename=\"{ascii_name}_{kind}\"; filename*=UTF-8''{encoded}_{kind}"
        )
        assert disposition_filename(answer.headers["content-disposition"]) == f"{name}_{kind}"


def test_the_race_date_given_with_the_solve_heads_its_race_card(client, solved):
    headers, solve, athlete = solved["headers"], solved["solve"], solved["athlete"]
    dated = client.post(
        f"{API}/solves",
        json={
            "athlete_id": athlete["id"],
            "course_id": solve["course_id"],
            "race_date": "2027-05-16",
        },
        headers=headers,
    )
    assert dated.status_code == 202, dated.text
    assert dated.json()["race_date"] == "2027-05-16"
    done = wait_until(client, dated.headers["location"], headers)
    card = client.get(f"{API}/solves/{done['id']}/plan?format=html", headers=headers).text
    assert "Sunday 16 May 2027" in card
    rerun = client.post(f"{API}/solves/{done['id']}/rerun", headers=headers)
    assert rerun.status_code == 202, rerun.text
    assert rerun.json()["race_date"] == "2027-05-16"  # solved again for the same race
    # the same request but for its date: the first solve's result, and the same targets
    assert done["reused_from_solve_id"] == solve["id"]
    band = solve["result"]["finish_band_s"]
    assert band is not None
    low, high = (
        f"{round(x) // 3600}:{round(x) % 3600 // 60:02d}:{round(x) % 60:02d}" for x in band
    )
    assert f"band {low}–{high}, ±1σ" in card
    undated = client.get(f"{API}/solves/{solve['id']}/plan?format=html", headers=headers).text
    assert "(no race date given)" in undated and "16 May 2027" not in undated
    for bad, words in (("2027-02-30", "valid date"), ("16/05/2027", "valid date")):
        refused = client.post(
            f"{API}/solves",
            json={"athlete_id": athlete["id"], "course_id": solve["course_id"], "race_date": bad},
            headers=headers,
        )
        assert refused.status_code == 422, bad
        assert refused.headers["content-type"] == "application/problem+json"
        assert words in refused.text and "race_date" in refused.text, refused.text
