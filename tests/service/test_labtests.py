"""Lab test uploads through the services and the thread job queue."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from sqlalchemy import select, update
from sqlalchemy.orm import Session

from pacinglab.athletes.models import Athlete, ParameterChange
from pacinglab.blobs import Blob
from pacinglab.errors import Conflict, Forbidden, InputError, NotFound
from pacinglab.jobs.runner import run_job
from pacinglab.jobs.runtime import Runtime, recover_interrupted
from pacinglab.labtests import service as labtests_service
from pacinglab.labtests.models import LabTest
from pacinglab.users.models import User

from support.service import (
    link_athlete_user,
    make_user,
    new_athlete,
    reload,
    stage,
    three_minute_test_bytes,
    upload,
    wait_for_jobs,
)
from support.synthetic_intervals import synthetic_interval_test
from support.writers import write_csv

# Table II, subject 14: the truth the synthetic 3MT is generated from.
CP_W, AWC_J, ALPHA_PER_S = 242.0, 7841.0, 0.0441
CP_TOLERANCE_W = 1.5  # the fit's CP SE is 0.11 W per W of noise (tests/support/synthetic.py)


def test_three_minute_test_is_fitted_and_applied(
    runtime: Runtime, db_session: Session, coach: User, tmp_path: Path
) -> None:
    athlete = new_athlete(db_session, coach, cp_w=250.0, awc_j=9000.0, alpha_per_s=None)
    test = upload(
        runtime,
        db_session,
        coach,
        athlete,
        three_minute_test_bytes(tmp_path, fit_file=True),
        filename="3mt.fit",
    )
    wait_for_jobs(runtime)

    test = reload(db_session, test.id)
    assert test.status == "done", test.error
    fit = test.result["fit"]
    assert abs(fit["cp_w"] - CP_W) < CP_TOLERANCE_W
    assert abs(fit["awc_j"] - AWC_J) / AWC_J < 0.02
    # Fig. 5: a point per second of the fade, and the fitted line from CP at an empty tank
    figure = test.result["energy_power"]
    assert len(figure["w_j"]) == len(figure["power_w"]) > 100
    assert figure["line_power_w"][0] == fit["cp_w"]
    assert test.started_at is not None and test.finished_at is not None
    assert runtime.blob_store.read(test.blob_sha256)[:1] != b""

    athlete = labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)
    db_session.commit()
    assert athlete.profile["cp_w"] == fit["cp_w"]
    assert athlete.profile["alpha_per_s"] == fit["alpha_per_s"]
    from_test = db_session.scalars(
        select(ParameterChange).where(ParameterChange.lab_test_id == test.id)
    ).all()
    assert {(c.key, c.value, c.source) for c in from_test} == {
        ("cp_w", fit["cp_w"], "lab_test"),
        ("awc_j", fit["awc_j"], "lab_test"),
        ("alpha_per_s", fit["alpha_per_s"], "lab_test"),
    }
    assert reload(db_session, test.id).applied_at is not None


def test_garbage_upload_fails_with_a_readable_reason(
    runtime: Runtime, db_session: Session, coach: User
) -> None:
    athlete = new_athlete(db_session, coach)
    test = upload(runtime, db_session, coach, athlete, b"this is not a ride\n", filename="ride.fit")
    wait_for_jobs(runtime)
    test = reload(db_session, test.id)
    assert test.status == "failed"
    assert "ride.fit" in test.error and "internal error" not in test.error
    with pytest.raises(Conflict, match="only a done test"):
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)


def test_real_ride_given_as_a_3mt_fails_and_leaves_the_athlete_alone(
    runtime: Runtime, db_session: Session, coach: User, shared_data: Path
) -> None:
    # The Edge 810 ride was fitted as CP 337 W with the paper's area above CP at −1567 J, and
    # applying it overwrote Sub 14's CP of 242 W
    athlete = new_athlete(db_session, coach)
    name = "Edge810-Vector-2013-08-16-15-35-10.fit"
    data = (shared_data / "rides" / name).read_bytes()
    test = upload(runtime, db_session, coach, athlete, data, filename=name)
    wait_for_jobs(runtime)
    test = reload(db_session, test.id)
    assert test.status == "failed" and test.result is None
    assert test.error.startswith(f"{name}: this is not a 3-minute all-out test")
    assert "area above CP (Fig. 2) is -1567 J" in test.error
    with pytest.raises(Conflict, match="only a done test"):
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)
    db_session.expire_all()
    assert db_session.get(Athlete, athlete.id).profile["cp_w"] == CP_W


def test_a_stored_fit_that_is_not_a_3mt_is_not_applied(
    runtime: Runtime, db_session: Session, coach: User, tmp_path: Path
) -> None:
    # A row stored before the checks (no `refusals`) with the Ardennes ride's alpha (0.548
    # 1/s): applying it checks it then, and says why instead of blaming the user ("did you
    # mean 0.0548?")
    athlete = new_athlete(db_session, coach)
    test = upload(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
    wait_for_jobs(runtime)
    test = reload(db_session, test.id)
    assert test.status == "done", test.error
    assert test.result["refusals"] == []  # the checks' answer, stored when the job ended
    stored_before = {key: value for key, value in test.result.items() if key != "refusals"}
    test.result = {**stored_before, "fit": {**test.result["fit"], "alpha_per_s": 0.548}}
    db_session.commit()
    with pytest.raises(InputError) as refused:
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)
    message = str(refused.value)
    assert message.startswith(f"lab test {test.id} cannot be applied: its file is not a 3-minute")
    assert "alpha_per_s = 0.5480 1/s lies outside the athlete range" in message
    assert "did you mean" not in message


def test_rolled_back_upload_leaves_no_blob_and_enqueues_nothing(
    recorded_runtime, tmp_path: Path
) -> None:
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = new_athlete(db_session, coach)
        test = stage(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
        assert runtime.blob_store.exists(test.blob_sha256)
        db_session.rollback()
        assert not runtime.blob_store.exists(test.blob_sha256)
        assert queue.jobs == []
        assert db_session.scalars(select(LabTest)).all() == []
        assert runtime.blob_store.orphans(db_session) == []


def test_rollback_keeps_a_blob_a_committed_row_uses(recorded_runtime, tmp_path: Path) -> None:
    runtime, queue = recorded_runtime
    data = three_minute_test_bytes(tmp_path)
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = new_athlete(db_session, coach)
        kept = upload(runtime, db_session, coach, athlete, data)
        assert queue.jobs == [("labtest", kept.id)]  # enqueued once the commit succeeded
        stage(runtime, db_session, coach, athlete, data, filename="again.csv")
        db_session.rollback()
        assert runtime.blob_store.read(kept.blob_sha256) == data
        assert queue.jobs == [("labtest", kept.id)]
        assert [b.sha256 for b in db_session.scalars(select(Blob))] == [kept.blob_sha256]


def test_failed_commit_removes_the_blob(recorded_runtime, tmp_path: Path) -> None:
    """A transaction that fails at commit (here: a row breaking a constraint) rolls back the
    upload with it."""
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = new_athlete(db_session, coach)
        test = stage(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
        db_session.add(User(email="coach@example.org", password_hash="x", role="coach"))
        with pytest.raises(Exception, match=r"(?i)unique"):
            db_session.commit()
        assert not runtime.blob_store.exists(test.blob_sha256)
        assert queue.jobs == []


def test_job_is_idempotent_and_an_interrupted_one_reruns(recorded_runtime, tmp_path: Path) -> None:
    runtime, queue = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        athlete = new_athlete(db_session, coach)
        test = upload(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
    context = runtime.job_context
    assert run_job(context, "labtest", test.id) == "done"
    with runtime.session_factory() as db_session:
        first = reload(db_session, test.id)
        finished_at, result = first.finished_at, first.result
    assert run_job(context, "labtest", test.id) is None  # already done: nothing happens
    with runtime.session_factory() as db_session:
        again = reload(db_session, test.id)
        assert (again.finished_at, again.result) == (finished_at, result)
        # a worker that stopped mid-job leaves the row running; start-up queues it again
        db_session.execute(update(LabTest).values(status="running", result=None))
        db_session.commit()
    assert run_job(context, "labtest", test.id) is None
    queue.jobs.clear()
    assert recover_interrupted(runtime.session_factory, queue) == 1
    assert queue.jobs == [("labtest", test.id)]
    assert run_job(context, "labtest", test.id) == "done"
    with runtime.session_factory() as db_session:
        assert reload(db_session, test.id).result["fit"] == result["fit"]


def test_tests_are_private_to_the_athletes_coach(
    runtime: Runtime, db_session: Session, coach: User, other_coach: User, tmp_path: Path
) -> None:
    athlete = new_athlete(db_session, coach)
    test = upload(runtime, db_session, coach, athlete, three_minute_test_bytes(tmp_path))
    wait_for_jobs(runtime)
    with pytest.raises(NotFound):
        labtests_service.get(db_session=db_session, user=other_coach, test_id=test.id)
    with pytest.raises(NotFound):
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=other_coach)
    with pytest.raises(NotFound):
        labtests_service.create(
            db_session=db_session,
            blob_store=runtime.blob_store,
            user=other_coach,
            athlete_id=athlete.id,
            kind="3mt",
            filename="x.csv",
            data=b"x",
        )
    listed = labtests_service.list_tests(
        db_session=db_session, user=other_coach, athlete_id=athlete.id
    )
    assert listed.total == 0

    rider = link_athlete_user(db_session, coach, athlete.id, "rider@example.org")
    seen = labtests_service.get(db_session=db_session, user=rider, test_id=test.id)
    assert seen.id == test.id
    with pytest.raises(Forbidden):
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=rider)


def test_listing_filters_by_athlete_and_pages(recorded_runtime, tmp_path: Path) -> None:
    runtime, _ = recorded_runtime
    with runtime.session_factory() as db_session:
        coach = make_user(db_session, "coach@example.org")
        first = new_athlete(db_session, coach, name="First")
        second = new_athlete(db_session, coach, name="Second")
        ids = [
            upload(
                runtime, db_session, coach, athlete, f"file {i}".encode(), filename=f"{i}.csv"
            ).id
            for i, athlete in enumerate([first, second, first, first, second])
        ]
        page = labtests_service.list_tests(
            db_session=db_session, user=coach, athlete_id=first.id, limit=2
        )
        assert page.total == 3
        assert [t.id for t in page.items] == [ids[3], ids[2]]  # newest first
        rest = labtests_service.list_tests(
            db_session=db_session, user=coach, athlete_id=first.id, limit=2, offset=2
        )
        assert [t.id for t in rest.items] == [ids[0]]
        assert labtests_service.list_tests(db_session=db_session, user=coach).total == 5


def test_upload_limits(runtime: Runtime, db_session: Session, coach: User) -> None:
    athlete = new_athlete(db_session, coach)
    for kind, data, message in (
        ("3mt", b"", "empty"),
        ("vo2max", b"x", "not one of"),
        ("ride", b"x" * 101, "limit"),
    ):
        with pytest.raises(InputError, match=message):
            labtests_service.create(
                db_session=db_session,
                blob_store=runtime.blob_store,
                user=coach,
                athlete_id=athlete.id,
                kind=kind,
                filename="f.csv",
                data=data,
                max_upload_bytes=100,
            )


def test_interval_tests_give_a_recovery_fit_to_apply(
    runtime: Runtime, db_session: Session, coach: User, tmp_path: Path
) -> None:
    """Two interval tests at different recovery powers define the line P_adj = a·P + b of
    Eq. (4); the synthetic tests follow Table II's a = 0.0772, b = 222.5 W. Two points leave
    no residual, so no standard errors; a third recovery power gives them, and applying that
    fit stores them in the profile beside a and b (the history records only a and b). Applying
    the two-point fit again clears them: its a and b have none."""
    athlete = new_athlete(db_session, coach, recovery_a=None, recovery_b_w=None)
    tests = []
    for i, (power_w, recovery_s) in enumerate(((0.0, 120), (150.0, 240), (80.0, 120))):
        time_s, power = synthetic_interval_test(
            CP_W,
            AWC_J,
            ALPHA_PER_S,
            0.0772,
            222.5,
            recovery_power_w=power_w,
            recovery_s=recovery_s,
            seed=i,
        )
        data = write_csv(tmp_path / f"interval-{i}.csv", time_s, power).read_bytes()
        tests.append(
            upload(runtime, db_session, coach, athlete, data, kind="interval", filename=f"i{i}.csv")
        )
        wait_for_jobs(runtime)
    first, second, third = (reload(db_session, t.id) for t in tests)
    assert first.status == second.status == third.status == "done", (
        first.error,
        second.error,
        third.error,
    )
    with pytest.raises(InputError, match="no recovery model"):
        labtests_service.apply_test(db_session=db_session, test_id=first.id, user=coach)
    fit = second.result["recovery_fit"]
    assert len(fit["tests"]) == 2
    assert fit["recovery_a_se"] is None and fit["recovery_b_se_w"] is None
    athlete = labtests_service.apply_test(db_session=db_session, test_id=second.id, user=coach)
    db_session.commit()
    assert athlete.profile["recovery_a"] == pytest.approx(0.0772, abs=0.05)
    assert athlete.profile["recovery_b_w"] == pytest.approx(222.5, abs=10.0)
    assert athlete.profile["recovery_a_se"] is None and athlete.profile["recovery_b_se_w"] is None

    fit = third.result["recovery_fit"]
    assert len(fit["points"]) == 3
    athlete = labtests_service.apply_test(db_session=db_session, test_id=third.id, user=coach)
    db_session.commit()
    profile = athlete.profile
    assert profile["recovery_a"] == fit["recovery_a"] == pytest.approx(0.0772, abs=0.02)
    assert profile["recovery_b_w"] == fit["recovery_b_w"] == pytest.approx(222.5, abs=3.0)
    for key in ("recovery_a_se", "recovery_b_se_w"):
        assert profile[key] == fit[key]
        assert math.isfinite(profile[key]) and profile[key] > 0.0
    from_third = db_session.scalars(
        select(ParameterChange).where(ParameterChange.lab_test_id == third.id)
    ).all()
    assert {c.key for c in from_third} == {"recovery_a", "recovery_b_w"}

    athlete = labtests_service.apply_test(db_session=db_session, test_id=second.id, user=coach)
    db_session.commit()
    assert athlete.profile["recovery_a_se"] is None and athlete.profile["recovery_b_se_w"] is None


def test_ride_has_a_summary_and_nothing_to_apply(
    runtime: Runtime, db_session: Session, coach: User, tmp_path: Path
) -> None:
    athlete = new_athlete(db_session, coach)
    time_s = list(range(1200))
    power_w = [200.0 if t < 600 else 300.0 for t in time_s]  # 10 min at 200 W, 10 min at 300 W
    data = write_csv(tmp_path / "ride.csv", time_s, power_w).read_bytes()
    test = upload(runtime, db_session, coach, athlete, data, kind="ride", filename="ride.csv")
    wait_for_jobs(runtime)
    test = reload(db_session, test.id)
    assert test.status == "done", test.error
    assert test.result["summary"]["mean_power_elapsed_w"] == pytest.approx(250.0)
    curve = dict(
        zip(
            test.result["power_curve"]["durations_s"],
            test.result["power_curve"]["mmp_w"],
            strict=True,
        )
    )
    assert curve[600] == pytest.approx(300.0)  # the best 10 minutes are the second half
    # 600 s at 58 W above CP spend 34.8 kJ, far beyond the 7841 J of AWC: the balance goes negative
    assert test.result["w_prime_balance"]["min_w_j"] < 0
    # ... to 7841 − (10 + 600·58) = −26959 J with the paper's model (the first 10 min recover
    # 242 − (0.0772·200 + 222.5) = 4.06 W at the cap, so only the 600 s at 300 W count)
    (warning,) = test.warnings
    assert warning.startswith("W' balance (paper model) falls to -26959 J (-344 % of AWC)")
    with pytest.raises(InputError, match="no parameters"):
        labtests_service.apply_test(db_session=db_session, test_id=test.id, user=coach)
