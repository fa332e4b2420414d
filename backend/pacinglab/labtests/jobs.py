"""The lab-test analysis as a job kind (`pacinglab.jobs.kinds`): a queued test's recording is
analysed (`service.analyse`, the time limit checked between its stages) and the document
stored on the row (`service.record_result`)."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from pacinglab.jobs.kinds import ANALYSIS_ADVICE, JobKind
from pacinglab.jobs.runner import RunningJob
from pacinglab.labtests import service
from pacinglab.labtests.models import LabTest


def _analyse(db_session: Session, job: RunningJob) -> dict[str, Any]:
    return service.analyse(
        db_session=db_session,
        blob_store=job.blob_store,
        test_id=job.row_id,
        between_stages=job.check_time,
    )


JOB_KIND = JobKind(
    name=service.JOB_KIND,
    model=LabTest,
    what="lab test",
    work="analysis",
    advice=ANALYSIS_ADVICE,
    claim=lambda db_session, row_id: service.claim(db_session=db_session, test_id=row_id),
    run=_analyse,
    record=lambda db_session, row_id, result: service.record_result(
        db_session=db_session, test_id=row_id, result=result
    ),
)
