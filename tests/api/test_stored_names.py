"""Names as they are stored and shown: without bidirectional controls or other invisible
characters (`pacinglab.text.clean_name`), through every route a name comes in by.

The spoof: U+202E (right-to-left override) before `lmx.csv` makes `hill\\u202elmx.csv` show as
`hillvsc.xml`, a file that looks like XML; stored cleaned it shows as what it is,
`hilllmx.csv`. A name that is nothing but invisible characters is refused (422) where a name is
required, and falls back to the file's where it is optional.
"""

from __future__ import annotations

import itertools
import unicodedata
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pacinglab.jobs.runtime import Runtime
from pacinglab.text import JOINERS

from support.api import (
    API,
    SUBJECT_14,
    add_athlete,
    course_csv,
    make_person,
    ride_csv,
    upload_test,
    wait_until,
)

RLO, LRI, PDI, RLM = "\u202e", "\u2066", "\u2069", "\u200f"
BIDI_CONTROLS = set("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u200e\u200f\u061c")


def invisible(name: str) -> list[str]:
    """The characters of `name` no stored name may hold: Cc, bidi controls, Cf but JOINERS."""
    return [
        c
        for c in name
        if c in BIDI_CONTROLS
        or unicodedata.category(c) == "Cc"
        or (unicodedata.category(c) == "Cf" and c not in JOINERS)
    ]


def test_a_spoofed_file_name_is_stored_and_shown_as_it_reads(
    client, runtime: Runtime, tmp_path: Path
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    uploaded = client.post(
        f"{API}/courses",
        files={"file": (f"hill{RLO}lmx.csv", course_csv(), "text/csv")},
        headers=headers,
    )
    assert uploaded.status_code == 201, uploaded.text
    course = uploaded.json()
    # no name given: the course is named after its file, cleaned as the file name is
    assert (course["filename"], course["name"]) == ("hilllmx.csv", "hilllmx")
    shown = client.get(f"{API}/courses/{course['id']}", headers=headers).json()
    assert (shown["filename"], shown["name"]) == ("hilllmx.csv", "hilllmx")

    named = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": f"{LRI}Stage\u00a04{PDI} TT\n"},
        headers=headers,
    )
    assert named.status_code == 201, named.text
    assert named.json()["name"] == "Stage\u00a04 TT"
    # a name of invisible characters only is optional here: the file's is taken
    unnamed = client.post(
        f"{API}/courses",
        files={"file": ("hill.csv", course_csv(), "text/csv")},
        data={"name": f"{RLO}{RLM}"},
        headers=headers,
    )
    assert unnamed.status_code == 201, unnamed.text
    assert unnamed.json()["name"] == "hill"

    athlete_id = add_athlete(client, coach)
    test = upload_test(client, athlete_id, f"ride{RLO}tif.csv", ride_csv(tmp_path), headers, "ride")
    assert test.status_code == 202, test.text
    assert test.json()["filename"] == "ridetif.csv"
    done = wait_until(client, test.headers["location"], headers)
    assert (done["status"], done["filename"]) == ("done", "ridetif.csv"), done
    blank = upload_test(client, athlete_id, f"{RLO}\u200b", ride_csv(tmp_path), headers, "ride")
    assert blank.status_code == 202, blank.text
    assert blank.json()["filename"] == "upload"  # the stored name when a file has none


def test_athlete_course_and_token_names_are_cleaned_and_blank_ones_refused(
    client, runtime: Runtime
) -> None:
    coach = make_person(runtime, "coach@example.org")
    headers = coach.headers
    created = client.post(
        f"{API}/athletes",
        json={"name": f"{RLO}Anna{PDI}\t\u200dMüller", "profile": SUBJECT_14},
        headers=headers,
    )
    assert created.status_code == 201, created.text
    athlete = created.json()
    # the tab is a space; the joiner at the start of a word joins nothing and goes
    assert (athlete["name"], athlete["profile"]["name"]) == ("Anna Müller", "Anna Müller")
    url = f"{API}/athletes/{athlete['id']}"
    renamed = client.patch(url, json={"name": "👩\u200d💻 Anna"}, headers=headers)
    assert renamed.status_code == 200, renamed.text
    assert renamed.json()["name"] == "👩\u200d💻 Anna"  # the joiner keeps one emoji

    for bad in (f"{RLO}{PDI}", "\x00\x07", "\u200d"):
        refused = client.post(
            f"{API}/athletes", json={"name": bad, "profile": SUBJECT_14}, headers=headers
        )
        assert refused.status_code == 422, refused.text
        assert "invisible characters" in refused.text, refused.text
        assert client.patch(url, json={"name": bad}, headers=headers).status_code == 422
    assert client.get(url, headers=headers).json()["name"] == "👩\u200d💻 Anna"

    course = client.post(
        f"{API}/courses", files={"file": ("c.csv", course_csv())}, headers=headers
    ).json()
    course_url = f"{API}/courses/{course['id']}"
    renamed = client.patch(course_url, json={"name": f"Stage 4{RLO}TT"}, headers=headers)
    assert (renamed.status_code, renamed.json()["name"]) == (200, "Stage 4TT")
    refused = client.patch(course_url, json={"name": f"{RLO}{RLM}"}, headers=headers)
    assert refused.status_code == 422, refused.text
    assert "invisible ones" in refused.json()["detail"], refused.text
    assert client.get(course_url, headers=headers).json()["name"] == "Stage 4TT"

    token = client.post(f"{API}/tokens", json={"name": f"laptop{RLO}"}, headers=headers)
    assert (token.status_code, token.json()["name"]) == (201, "laptop")
    refused = client.post(f"{API}/tokens", json={"name": RLO}, headers=headers)
    assert refused.status_code == 422, refused.text
    assert "right-to-left override" in refused.json()["detail"]


COACHES = itertools.count()
NAMES = st.text(
    alphabet=st.one_of(
        st.characters(categories=["Cc", "Cf", "Zs", "Zl", "Zp"]),
        st.sampled_from(sorted(BIDI_CONTROLS | JOINERS)),
        st.characters(categories=["Lu", "Ll", "Lo", "Nd", "So", "Mn"]),
    ),
    min_size=1,
    max_size=40,
)


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(name=NAMES)
def test_no_stored_name_holds_a_control_or_bidirectional_character(
    client, runtime: Runtime, name: str
) -> None:
    coach = make_person(runtime, f"coach{next(COACHES)}@example.org")
    headers = coach.headers
    athlete = client.post(
        f"{API}/athletes", json={"name": name, "profile": SUBJECT_14}, headers=headers
    )
    course = client.post(
        f"{API}/courses",
        files={"file": (f"{name}.csv", course_csv(), "text/csv")},
        data={"name": name},
        headers=headers,
    )
    assert athlete.status_code in (201, 422), athlete.text
    assert course.status_code == 201, course.text
    stored = [course.json()["name"], course.json()["filename"]]
    if athlete.status_code == 201:
        stored.append(
            client.get(f"{API}/athletes/{athlete.json()['id']}", headers=headers).json()["name"]
        )
    for kept in stored:
        assert kept and kept == kept.strip() and not invisible(kept), (name, kept)
        assert kept[0] not in JOINERS and kept[-1] not in JOINERS, (name, kept)
