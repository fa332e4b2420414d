"""The what-if run as a job kind (`pacinglab.jobs.kinds`): a queued run's base and changed
problems are solved (`service.compute`), `rows_done` written after each row
(`RunningJob.report`), and the table stored (`service.record_result`)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from pacinglab.jobs.kinds import SOLVE_ADVICE, JobKind
from pacinglab.jobs.runner import RunningJob
from pacinglab.whatifs import service
from pacinglab.whatifs.models import WhatIfRun


def _solve_rows(db_session: Session, job: RunningJob) -> dict[str, Any]:
    def rows_solved(rows_done: int, _rows_total: int) -> None:
        job.report(
            lambda session: service.set_progress(
                db_session=session, whatif_id=job.row_id, rows_done=rows_done
            )
        )

    return service.compute(db_session=db_session, whatif_id=job.row_id, progress=rows_solved)


JOB_KIND = JobKind(
    name=service.JOB_KIND,
    model=WhatIfRun,
    what="what-if run",
    advice=SOLVE_ADVICE,
    claim=lambda db_session, row_id: service.claim(db_session=db_session, whatif_id=row_id),
    run=_solve_rows,
    record=lambda db_session, row_id, result: service.record_result(
        db_session=db_session, whatif_id=row_id, result=result
    ),
)
