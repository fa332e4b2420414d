"""A fitted value's standard error is stored beside it in the profile, and only while the value
is the fitted one: a value typed in by hand has none (the finish band then takes it as known)."""

from __future__ import annotations

import math
from pathlib import Path

from sqlalchemy import select
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import ParameterChange
from pacinglab.jobs.runtime import Runtime
from pacinglab.labtests import service as labtests_service
from pacinglab.users.models import User

from support.service import new_athlete, reload, three_minute_test_bytes, upload, wait_for_jobs


def test_a_fit_stores_its_errors_and_a_value_typed_in_drops_its_own(
    runtime: Runtime, db_session: Session, coach: User, tmp_path: Path
) -> None:
    athlete = new_athlete(db_session, coach, cp_w=250.0, awc_j=9000.0, alpha_per_s=None)
    test = upload(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
    wait_for_jobs(runtime)
    fit = reload(db_session, test.id).result["fit"]
    athlete = labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)
    db_session.commit()
    for key in ("cp_se_w", "awc_se_j", "alpha_se_per_s"):
        assert athlete.profile[key] == fit[key]
        assert math.isfinite(fit[key]) and fit[key] > 0.0
    # the errors are not history of their own: the fit's three values are
    keys = set(
        db_session.scalars(
            select(ParameterChange.key).where(ParameterChange.lab_test_id == test.id)
        ).all()
    )
    assert keys == {"cp_w", "awc_j", "alpha_per_s"}

    # a new name, or CP typed in at the fitted value, keeps every error
    same = {"name": "Sub 14 (2026)", "cp_w": athlete.profile["cp_w"]}
    athlete = athletes_service.update_profile(
        db_session=db_session, user=coach, athlete_id=athlete.id, changes=same
    )
    assert athlete.profile["cp_se_w"] == fit["cp_se_w"]

    # CP typed in at another value has no standard error; AWC and alpha keep theirs
    athlete = athletes_service.update_profile(
        db_session=db_session, user=coach, athlete_id=athlete.id, changes={"cp_w": 245.0}
    )
    db_session.commit()
    assert athlete.profile["cp_w"] == 245.0
    assert athlete.profile["cp_se_w"] is None
    assert athlete.profile["awc_se_j"] == fit["awc_se_j"]
    assert athlete.profile["alpha_se_per_s"] == fit["alpha_se_per_s"]
