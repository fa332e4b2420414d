"""The names of plan downloads and of what a head unit shows: ASCII slugs, the original names
read back from Content-Disposition by the standard library's `email` parser (RFC 2231, of
which RFC 6266's `filename*` is the HTTP form), and 15 characters at most on an Edge."""

from __future__ import annotations

import pytest

from pacinglab.plans.names import (
    athlete_download_names,
    content_disposition,
    course_point_name,
    download_names,
    head_unit_name,
    slug,
)

from support.readers import disposition_filename


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Zoë Brûlé", "zoe-brule"),
        ("Nuits-St-Georges", "nuits-st-georges"),
        ("  TdF24 — s7 ITT!  ", "tdf24-s7-itt"),
        ("Ærø Ø", "r"),  # Æ and Ø have no ASCII decomposition: dropped, not guessed
        ("東京", "course"),  # nothing ASCII left: the fallback
        ("../../etc/passwd", "etc-passwd"),  # no path in a file name
    ],
)
def test_a_slug_is_lowercase_ascii_joined_by_hyphens(text, expected):
    assert slug(text, "course") == expected


def test_a_long_name_is_cut_at_a_hyphen_to_40_characters():
    cut = slug("Grand Prix des Nations contre-la-montre individuel 2027", "course")
    assert cut == "grand-prix-des-nations-contre-la-montre"  # 39 characters, at a word
    assert len(slug("x" * 90, "course")) == 40  # no hyphen to cut at


def test_the_original_names_go_along_in_filename_star_and_read_back():
    ascii_name, original = download_names("Zoë Brûlé", "Nuits-St-Georges", "workout.fit")
    assert ascii_name == "zoe-brule_nuits-st-georges_workout.fit"
    header = content_disposition(ascii_name, original)
    assert header.startswith('attachment; filename="zoe-brule_nuits-st-georges_workout.fit"; ')
    assert "filename*=UTF-8''Zo%C3%AB%20Br%C3%BB" in header
    assert disposition_filename(header) == "Zoë Brûlé_Nuits-St-Georges_workout.fit"
    # a name that is its own slug carries no filename*
    same = content_disposition(*download_names("ana", "col", "plan.zwo"))
    assert same == 'attachment; filename="ana_col_plan.zwo"'
    assert disposition_filename(same) == "ana_col_plan.zwo"
    # quotes, slashes and control characters never reach the header
    ascii_name, original = download_names('A "B"\\/\n', "", "plan.erg")
    assert ascii_name == "a-b_course_plan.erg" and original == "A B_course_plan.erg"


@pytest.mark.parametrize(
    ("athlete", "ascii_name", "saved_as"),
    [
        ("Zoë Brûlé", "zoe-brule_3mt.fit", "Zoë Brûlé_3mt.fit"),  # accents dropped, kept in *
        ("東京", "athlete_3mt.fit", "東京_3mt.fit"),  # nothing ASCII: the fallback, name in *
        ("ana", "ana_3mt.fit", "ana_3mt.fit"),  # its own slug: no filename*
        ("", "athlete_3mt.fit", "athlete_3mt.fit"),  # no name at all: the fallback in both
    ],
)
def test_an_athlete_download_is_named_for_the_athlete(athlete, ascii_name, saved_as):
    names = athlete_download_names(athlete, "3mt.fit")
    assert names[0] == ascii_name
    assert disposition_filename(content_disposition(*names)) == saved_as


@pytest.mark.parametrize(
    ("text", "shown"),
    [
        ("TdF24 s7 ITT", "TdF24 s7 ITT"),
        ("Col du Galibier ITT", "Col du Galibier"),  # the words that fit in 15
        ("Nuits-St-Georges TT", "Nuits-St-George"),  # a first word of 16 characters: cut
        ("  two   spaces  ", "two spaces"),
    ],
)
def test_a_head_unit_name_has_at_most_15_characters(text, shown):
    assert head_unit_name(text) == shown and len(shown) <= 15


def test_a_course_point_is_named_by_its_target_and_kind():
    assert course_point_name(265.4, "climb") == "265 W climb"
    assert course_point_name(180.0, "coast") == "180 W freewheel"  # 15 characters
    assert course_point_name(1000.0, "coast") == "1000 W"  # 16 would not fit
