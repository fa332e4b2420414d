"""Lab test uploads, their analysis and applying a fit to the athlete's profile.

Analyses by kind (each reads the file with `pacinglab.io.read_activity_bytes`, then
`power_1hz`):

- `3mt`: `fit_three_minute_test(...).to_dict()` under `fit`, and the paper's Fig. 5 (energy
  left against power over the fade, and the fitted line P = alpha·w + CP) under
  `energy_power` (`energy_power_points`); applying it sets cp_w, awc_j and alpha_per_s.
- `interval`: `analyse_interval_test` with the athlete's CP, AWC and alpha under `analysis`, and
  `fit_recovery_model` over all the athlete's interval tests analysed with the same CP and AWC
  under `recovery_fit`; applying it sets recovery_a and recovery_b_w.
- `ride`: `summarise_activity` under `summary`, the mean-maximal power curve under
  `power_curve`, and the W' balance (the paper's model when a and b are known, Skiba's
  integral model otherwise) under `w_prime_balance`, whose warning (W' below −10 % of AWC:
  the profile underrates the athlete) is the test's. A ride has nothing to apply.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.models import Athlete
from pacinglab.blobs import BlobStore
from pacinglab.db.base import json_safe, utc_now
from pacinglab.db.engine import defer_job
from pacinglab.db.job_rows import JOB_STATUSES, JobRows
from pacinglab.db.pagination import DEFAULT_PAGE_LIMIT, Page, paginate
from pacinglab.errors import Conflict, FieldError, InputError, NotFound
from pacinglab.jobs.limits import require_queue_room
from pacinglab.labtests.formats import check_activity_file
from pacinglab.labtests.models import LAB_TEST_KINDS, LabTest
from pacinglab.labtests.schemas import LabTestDetail
from pacinglab.upload_checks import (
    UPLOAD_FIELD,
    check_upload_size,
    clean_filename,
    refusing_the_file,
)
from pacinglab.users.models import User

JOB_KIND = "labtest"
THREE_MINUTE_TEST_QUALITY = ("r_squared", "residual_w", "cp_se_w", "awc_se_j", "alpha_se_per_s")


def create(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    athlete_id: int,
    kind: str,
    filename: str,
    data: bytes,
    max_upload_bytes: int | None = None,
    max_queued: int | None = None,
) -> LabTest:
    """Store an upload for the athlete and queue its analysis (after the transaction commits);
    QueueFull when the user would have more than `max_queued` jobs queued (solves, what-if
    runs, lab tests).

    Only the athlete's coach may upload (Forbidden otherwise). FieldError for an unknown kind
    or an empty file, UploadTooLarge for one over `max_upload_bytes`; a file that cannot be
    read fails in its job.
    """
    athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="upload lab tests"
    )
    if kind not in LAB_TEST_KINDS:
        raise FieldError(
            f"test kind {kind!r} is not one of {', '.join(LAB_TEST_KINDS)}", loc=("kind",)
        )
    if not data:
        raise FieldError(
            f"{filename} is empty; upload the file the head unit or ergometer saved",
            loc=(UPLOAD_FIELD,),
        )
    check_upload_size(len(data), max_upload_bytes, filename)
    name = clean_filename(filename, "upload")
    sha256 = blob_store.stage(db_session, data)
    test = LabTest(
        athlete_id=athlete_id,
        kind=kind,
        filename=name,
        blob_sha256=sha256,
        status="queued",
        warnings=[],
        created_by_id=user.id,
    )
    db_session.add(test)
    db_session.flush()
    require_queue_room(db_session, user_id=user.id, added=1, limit=max_queued, what="this lab test")
    defer_job(db_session, JOB_KIND, test.id)
    return test


def read_upload(*, filename: str | None, data: bytes, max_upload_bytes: int | None = None) -> str:
    """The name a recording just received is stored under (`clean_filename`), once it reads
    as an activity with power: a FieldError at the form's `file` naming the file and what is
    wrong otherwise (`refusing_the_file`), UploadTooLarge over `max_upload_bytes`.

    Uses no database, so that the web service reads the file (a second for a 20 MB CSV, most
    of a minute for a 20 MB FIT file) before its write transaction begins; `create` stores
    it, and only the fit runs in the job.
    """
    filename = clean_filename(filename, "upload")
    check_upload_size(len(data), max_upload_bytes, filename)
    with refusing_the_file():
        check_activity_file(data, filename)
    return filename


def upload(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    athlete_id: int,
    kind: str,
    filename: str | None,
    data: bytes,
    max_upload_bytes: int | None = None,
    max_queued: int | None = None,
) -> LabTest:
    """`create`, for a file just received: it is read first (`read_upload`), so that a file
    that is not a readable recording with power is refused at once (a FieldError at the form's
    `file`, naming the file and what is wrong) and nothing is stored; only the fit runs in the
    job."""
    athletes_service.get_for_change(
        db_session=db_session, user=user, athlete_id=athlete_id, action="upload lab tests"
    )
    filename = read_upload(filename=filename, data=data, max_upload_bytes=max_upload_bytes)
    return create(
        db_session=db_session,
        blob_store=blob_store,
        user=user,
        athlete_id=athlete_id,
        kind=kind,
        filename=filename,
        data=data,
        max_upload_bytes=max_upload_bytes,
        max_queued=max_queued,
    )


def get(*, db_session: Session, user: User, test_id: int) -> LabTest:
    """A lab test of an athlete `user` may see; NotFound otherwise."""
    test = db_session.get(LabTest, test_id)
    if test is None:
        raise NotFound(f"no lab test {test_id} among the tests you can see")
    try:
        athletes_service.get(db_session=db_session, user=user, athlete_id=test.athlete_id)
    except NotFound:
        raise NotFound(f"no lab test {test_id} among the tests you can see") from None
    return test


def list_tests(
    *,
    db_session: Session,
    user: User,
    athlete_id: int | None = None,
    kind: str | None = None,
    status: str | None = None,
    limit: int = DEFAULT_PAGE_LIMIT,
    offset: int = 0,
) -> Page[LabTest]:
    """The lab tests `user` may see, newest first, optionally of one athlete, kind or status."""
    query = select(LabTest).where(
        LabTest.athlete_id.in_(athletes_service.visible_athlete_ids(user))
    )
    if athlete_id is not None:
        query = query.where(LabTest.athlete_id == athlete_id)
    if kind is not None:
        if kind not in LAB_TEST_KINDS:
            raise InputError(f"test kind {kind!r} is not one of {', '.join(LAB_TEST_KINDS)}")
        query = query.where(LabTest.kind == kind)
    if status is not None:
        if status not in JOB_STATUSES:
            raise InputError(f"status {status!r} is not one of {', '.join(JOB_STATUSES)}")
        query = query.where(LabTest.status == status)
    query = query.order_by(LabTest.id.desc())
    return paginate(db_session, query, limit=limit, offset=offset)


def retry(
    *, db_session: Session, user: User, test_id: int, max_queued: int | None = None
) -> LabTest:
    """Queue a failed test again (say, after correcting the athlete's CP for an interval
    test), as a new job: it counts against the coach's queue limit (QueueFull past
    `max_queued`, nothing changed) and starts afresh, with no attempts, lease or times of the
    run that failed, handed to the queue now, asked for by `user`."""
    test = get(db_session=db_session, user=user, test_id=test_id)
    athletes_service.require_coach(user, "re-run lab tests")
    if test.status != "failed":
        raise Conflict(f"lab test {test_id} is {test.status}; only a failed test is re-run")
    return _queue_again(db_session, test, user, max_queued, "running this lab test again")


def refile(
    *, db_session: Session, user: User, test_id: int, kind: str, max_queued: int | None = None
) -> LabTest:
    """File a test under another kind (a ride uploaded as a 3MT by mistake, say) and analyse
    it again as that kind, as a new job (`retry`'s queue limit and fresh start). The same kind
    changes nothing. Conflict while it is queued or running, and for a test whose values the
    profile took (`applied_at`): those stay in the profile whatever the file is called."""
    test = get(db_session=db_session, user=user, test_id=test_id)
    athletes_service.require_coach(user, "re-file lab tests")
    if kind not in LAB_TEST_KINDS:
        raise FieldError(f"kind {kind!r} is not one of {', '.join(LAB_TEST_KINDS)}", loc=("kind",))
    if kind == test.kind:
        return test
    if test.status not in ("done", "failed"):
        raise Conflict(
            f"lab test {test_id} is {test.status}: wait until its analysis ends, then file it "
            f"as a {kind}"
        )
    if test.applied_at is not None:
        raise Conflict(
            f"lab test {test_id}'s values were applied to the athlete's profile: they stay "
            "there whatever the test is filed as; upload the file again as a "
            f"{kind} instead"
        )
    test.kind = kind
    return _queue_again(db_session, test, user, max_queued, f"analysing this test as a {kind}")


def _queue_again(
    db_session: Session, test: LabTest, user: User, max_queued: int | None, what: str
) -> LabTest:
    """The test queued again as a new job, asked for by `user`: no result, attempts, lease or
    times of its last run; QueueFull past `max_queued` (naming `what`), nothing changed."""
    test.status, test.error, test.result, test.warnings = "queued", None, None, []
    test.attempts, test.started_at, test.finished_at = 0, None, None
    test.lease_until, test.heartbeat_at, test.enqueued_at = None, None, utc_now()
    test.created_by_id = user.id
    db_session.flush()
    require_queue_room(db_session, user_id=user.id, added=1, limit=max_queued, what=what)
    defer_job(db_session, JOB_KIND, test.id)
    return test


def delete(*, db_session: Session, user: User, test_id: int) -> None:
    """Delete a lab test (its stored file stays while another row uses it)."""
    test = get(db_session=db_session, user=user, test_id=test_id)
    athletes_service.require_coach(user, "delete lab tests")
    db_session.delete(test)
    db_session.flush()


def claim(*, db_session: Session, test_id: int) -> bool:
    """Mark a queued test running; False when it is not queued (done, failed, or taken)."""
    return JobRows(LabTest).claim(db_session, test_id)


def analyse(
    *,
    db_session: Session,
    blob_store: BlobStore,
    test_id: int,
    between_stages: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """The analysis document of a test (module docstring), JSON-ready. Raises InputError with
    a message for the user when the file cannot be read or analysed. `between_stages`, when
    given, is called after reading the file, after resampling it to 1 Hz and after the
    analysis (the job's time limit: what it raises stops the analysis there)."""
    from pacinglab.io import power_1hz, read_activity_bytes

    check = between_stages or (lambda: None)
    test = db_session.get(LabTest, test_id)
    if test is None:
        raise NotFound(f"no lab test {test_id}")
    athlete = db_session.get(Athlete, test.athlete_id)
    assert athlete is not None
    series = read_activity_bytes(blob_store.read(test.blob_sha256), test.filename)
    check()
    time_s, power_w = power_1hz(series)
    check()
    document: dict[str, Any] = {"kind": test.kind, "file_repairs": list(series.repairs)}
    if test.kind == "3mt":
        document.update(_analyse_three_minute_test(time_s, power_w, test.filename))
    elif test.kind == "interval":
        document.update(_analyse_interval(db_session, athlete, test, time_s, power_w))
    else:
        document.update(_analyse_ride(athlete, series, power_w))
    check()
    return json_safe(document)


def record_result(*, db_session: Session, test_id: int, result: dict[str, Any]) -> LabTest:
    """Store a finished analysis: status done, the result and its warnings. Only over a
    running row: NotFound when it was deleted, or queued again for another worker meanwhile."""
    test = db_session.get(LabTest, test_id, with_for_update=True)
    if test is None or test.status != "running":
        raise NotFound(f"no running lab test {test_id}")
    test.status, test.result, test.error = "done", result, None
    test.warnings = list(result.get("warnings", []))
    test.finished_at = utc_now()
    db_session.flush()
    return test


def apply_test(*, db_session: Session, test_id: int, user: User | None = None) -> Athlete:
    """Write a done test's fitted parameters into its athlete's profile and history.

    With `user`, they must be the athlete's coach (NotFound / Forbidden otherwise); without,
    the caller is trusted. Conflict when the test is not done; InputError when it has nothing
    to apply (a ride, or too few interval tests for a recovery fit) or the values do not fit
    the rest of the profile.
    """
    if user is not None:
        test = get(db_session=db_session, user=user, test_id=test_id)
        athletes_service.require_coach(user, "apply lab tests")
    else:
        test = db_session.get(LabTest, test_id)
        if test is None:
            raise NotFound(f"no lab test {test_id}")
    if not is_done(test):
        raise Conflict(f"lab test {test_id} is {test.status}; only a done test can be applied")
    values = fitted_parameters(test)
    athlete = db_session.get(Athlete, test.athlete_id)
    assert athlete is not None
    athletes_service.set_parameters(
        db_session=db_session, athlete=athlete, values=values, user=user, lab_test_id=test.id
    )
    test.applied_at = utc_now()
    db_session.flush()
    return athlete


def is_done(test: LabTest) -> bool:
    """Whether a test's analysis has finished and its result is stored."""
    return test.status == "done" and test.result is not None


def detail(test: LabTest) -> LabTestDetail:
    """A lab test with, once done, its fitted values (None when it has nothing to apply) and
    their quality."""
    answer = LabTestDetail.model_validate(test)
    if not is_done(test):
        return answer
    result = test.result or {}
    try:
        fit = fitted_parameters(test)
    except InputError:
        fit = None
    if test.kind == "3mt":
        quality = {key: (result.get("fit") or {}).get(key) for key in THREE_MINUTE_TEST_QUALITY}
    elif test.kind == "interval":
        quality = {"r_squared": (result.get("recovery_fit") or {}).get("r_squared")}
    else:
        quality = None
    return answer.model_copy(update={"fit": fit, "quality": quality})


def _standard_errors(fit: dict[str, Any], keys: tuple[str, ...]) -> dict[str, float | None]:
    """The standard errors a stored fit records under `keys` (None where it has none, an old
    result's or a non-finite one), to store beside the fitted values."""
    found: dict[str, float | None] = {}
    for key in keys:
        value = fit.get(key)
        finite = isinstance(value, int | float) and math.isfinite(value) and value >= 0.0
        found[key] = float(value) if finite else None
    return found


def fitted_parameters(test: LabTest) -> dict[str, float]:
    """The profile values a done test gives; InputError when it gives none."""
    result = test.result or {}
    if test.kind == "3mt":
        fit = result.get("fit") or {}
        refusals = _stored_refusals(result)
        if refusals is None:  # a result 0013_three_minute_test_refusals could not read
            from pacinglab.physiology.three_minute_test import stored_fit_refusals

            refusals = stored_fit_refusals(fit)
        if refusals:
            raise InputError(
                f"lab test {test.id} cannot be applied: its file is not a 3-minute all-out test "
                f"({'; '.join(refusals)}); upload a 3MT and apply that"
            )
        values = {"cp_w": fit["cp_w"], "awc_j": fit["awc_j"], "alpha_per_s": fit["alpha_per_s"]}
        return {**values, **_standard_errors(fit, ("cp_se_w", "awc_se_j", "alpha_se_per_s"))}
    if test.kind == "interval":
        recovery = result.get("recovery_fit") or {}
        if recovery.get("recovery_a") is None or recovery.get("recovery_b_w") is None:
            reason = recovery.get("reason") or "the recovery fit found no line"
            raise InputError(f"lab test {test.id} has no recovery model to apply: {reason}")
        values = {"recovery_a": recovery["recovery_a"], "recovery_b_w": recovery["recovery_b_w"]}
        return {**values, **_standard_errors(recovery, ("recovery_a_se", "recovery_b_se_w"))}
    raise InputError(
        f"lab test {test.id} is a ride: it has a summary and a W' balance but no parameters "
        "to apply; upload a 3MT or interval tests to calibrate the athlete"
    )


def _stored_refusals(result: dict[str, Any]) -> tuple[str, ...] | None:
    """Why a 3MT's analysis found its file not a 3MT, as stored when its job ended (`refusals`,
    empty for a fit); None for a result stored before, or one that no longer reads."""
    refusals = result.get("refusals")
    if not isinstance(refusals, list) or not all(isinstance(r, str) for r in refusals):
        return None
    return tuple(refusals)


def _analyse_three_minute_test(
    time_s: np.ndarray, power_w: np.ndarray, filename: str
) -> dict[str, Any]:
    from pacinglab.physiology.three_minute_test import (
        energy_power_points,
        fit_three_minute_test,
    )

    try:
        fit = fit_three_minute_test(time_s, power_w)
    except InputError as error:
        raise InputError(f"{filename}: {error}") from None
    return {
        "fit": fit.to_dict(),
        "energy_power": energy_power_points(time_s, power_w, fit).to_dict(),
        "warnings": list(fit.warnings),
        "refusals": [],  # `fit_three_minute_test` refuses a file that is not a 3MT
    }


def _analyse_interval(
    db_session: Session, athlete: Athlete, test: LabTest, time_s: np.ndarray, power_w: np.ndarray
) -> dict[str, Any]:
    from pacinglab.physiology.recovery import (
        IntervalTestAnalysis,
        analyse_interval_test,
        fit_recovery_model,
    )

    profile = athletes_service.profile_of(athlete)
    try:
        analysis = analyse_interval_test(
            time_s,
            power_w,
            cp_w=profile.cp_w,
            awc_j=profile.awc_j,
            alpha_per_s=profile.alpha_per_s,
            label=test.filename,
        )
    except InputError as error:
        raise InputError(f"{test.filename}: {error}") from None
    earlier = db_session.scalars(
        select(LabTest).where(
            LabTest.athlete_id == athlete.id,
            LabTest.kind == "interval",
            LabTest.status == "done",
            LabTest.id != test.id,
        )
    )
    analyses = [analysis]
    for other in earlier:
        stored = dict((other.result or {}).get("analysis") or {})
        if not stored or stored.get("cp_w") is None or stored.get("awc_j") is None:
            continue
        same_athlete_state = round(stored["cp_w"], 1) == round(profile.cp_w, 1) and round(
            stored["awc_j"]
        ) == round(profile.awc_j)
        if same_athlete_state:
            stored["warnings"] = tuple(stored.get("warnings") or ())
            analyses.append(IntervalTestAnalysis(**stored))
    recovery = fit_recovery_model(analyses)
    return {
        "analysis": analysis.to_dict(),
        "recovery_fit": recovery.to_dict(),
        "warnings": list(dict.fromkeys([*analysis.warnings, *recovery.warnings])),
    }


def _analyse_ride(athlete: Athlete, series: Any, power_w: np.ndarray) -> dict[str, Any]:
    from pacinglab.io import summarise_activity
    from pacinglab.physiology.power_curve import DEFAULT_DURATIONS_S, mean_maximal_power
    from pacinglab.physiology.wbal import w_prime_balance

    profile = athletes_service.profile_of(athlete)
    durations_s = [int(d) for d in DEFAULT_DURATIONS_S]
    with_recovery = profile.recovery_a is not None and profile.recovery_b_w is not None
    balance = w_prime_balance(
        power_w,
        cp_w=profile.cp_w,
        awc_j=profile.awc_j,
        model="paper" if with_recovery else "skiba-integral",
        recovery_a=profile.recovery_a,
        recovery_b_w=profile.recovery_b_w,
    )
    return {
        "summary": summarise_activity(series).to_dict(),
        "power_curve": {
            "durations_s": durations_s,
            "mmp_w": mean_maximal_power(power_w, durations_s).tolist(),
        },
        "w_prime_balance": balance.to_dict(),
        "warnings": list(balance.warnings),
    }
