"""The solve as a job kind (`pacinglab.jobs.kinds`): a queued solve's stored request is solved
(`service.compute`), its progress written as the solver reports it (at most 4 times a second,
`RunningJob.report_progress`), and the solution document stored (`service.record_result`)."""

from __future__ import annotations

from sqlalchemy.orm import Session

from pacinglab.jobs.kinds import SOLVE_ADVICE, JobKind
from pacinglab.jobs.runner import RunningJob
from pacinglab.solves import service
from pacinglab.solves.models import Solve


def _solve(db_session: Session, job: RunningJob) -> service.ComputedSolve:
    def progress(fraction: float) -> None:
        job.report_progress(
            fraction,
            lambda session: service.set_progress(
                db_session=session, solve_id=job.row_id, progress=fraction
            ),
        )

    return service.compute(db_session=db_session, solve_id=job.row_id, progress=progress)


JOB_KIND = JobKind(
    name=service.JOB_KIND,
    model=Solve,
    what="solve",
    advice=SOLVE_ADVICE,
    claim=lambda db_session, row_id: service.claim(db_session=db_session, solve_id=row_id),
    run=_solve,
    record=lambda db_session, row_id, result: service.record_result(
        db_session=db_session, solve_id=row_id, result=result
    ),
)
