"""The job kinds, each declared once in its own domain and found here.

A kind is a `JobKind` named `JOB_KIND` in its domain's `jobs.py` (`pacinglab/solves/jobs.py`,
`pacinglab/labtests/jobs.py`, `pacinglab/whatifs/jobs.py`): its name (what the queue and the
Celery task carry), its ORM model (a `JobRow`), how to claim a queued row, how to compute the
result of a claimed one and how to store it. Everything every kind shares is written once and
reads the kinds from `job_kinds()`: the runner (lease, heartbeat, time limit, transient
errors, failure, logs: `pacinglab.jobs.runner`), the fair claim of the Celery workers, the
reaper, the embedded queue's owners, the recovery at start and the per-coach queue limit.

`job_kinds()` imports the domains' `jobs.py` modules the first time it is called, not when
this module is imported: a domain's service may use the queue limit (`pacinglab.jobs.limits`)
without importing every other domain.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from sqlalchemy.orm import Session

from pacinglab.db.job_rows import JobRow, JobRows

if TYPE_CHECKING:
    from pacinglab.jobs.runner import RunningJob

Row = TypeVar("Row", bound=JobRow)

SOLVE_ADVICE = "use a coarser preset or a shorter course"
ANALYSIS_ADVICE = "upload a shorter recording, or one test per file"


@dataclass(frozen=True)
class JobKind(Generic[Row]):
    """One kind of job, as its domain declares it.

    - `name`: the kind the queue and the Celery task carry (`"solve"`), and the logs' prefix;
    - `model`: the ORM model of its rows (a `JobRow`);
    - `what`: what a user calls one row (`"what-if run"`), in the reasons and messages;
    - `claim(db_session, row_id)`: mark a queued row running (`JobRows.claim`, and the kind's
      own columns: a solve's progress 0); False when it was not queued;
    - `run(db_session, job)`: the result document of a claimed row, computed with the
      session given; `job` (`pacinglab.jobs.runner.RunningJob`) reports progress, checks the
      time limit and raises `SolveCancelled` once the row is no longer running;
    - `record(db_session, row_id, result)`: store the result over the running row (NotFound
      when it is no longer running: cancelled, deleted or queued again);
    - `work`: what the time limit and an internal error call the work (`"analysis"`; `what`
      when empty), and `advice`: what to do when it took too long.
    """

    name: str
    model: type[Row]
    what: str
    claim: Callable[[Session, int], bool]
    run: Callable[[Session, RunningJob], dict[str, Any]]
    record: Callable[[Session, int, dict[str, Any]], object]
    work: str = ""
    advice: str = SOLVE_ADVICE

    @property
    def rows(self) -> JobRows[Row]:
        """The state changes of this kind's rows."""
        return JobRows(self.model)

    @property
    def work_name(self) -> str:
        """What the work is called in a reason: `work`, or `what` when it has none."""
        return self.work or self.what


PACKAGE_DIR = Path(__file__).resolve().parent.parent


@functools.cache
def job_kinds() -> dict[str, JobKind[Any]]:
    """Every job kind by name, in the order of their domains' names: the `JOB_KIND` of each
    `pacinglab/<domain>/jobs.py`."""
    kinds: dict[str, JobKind[Any]] = {}
    for declaration in sorted(PACKAGE_DIR.glob("*/jobs.py")):
        module = importlib.import_module(f"pacinglab.{declaration.parent.name}.jobs")
        kind: JobKind[Any] = module.JOB_KIND
        if kind.name in kinds:
            raise RuntimeError(f"two domains declare the job kind {kind.name!r}")
        kinds[kind.name] = kind
    return kinds


def job_kind(name: str) -> JobKind[Any]:
    """The kind named `name`; ValueError naming the known ones otherwise."""
    kinds = job_kinds()
    try:
        return kinds[name]
    except KeyError:
        raise ValueError(f"unknown job kind {name!r}; known: {', '.join(kinds)}") from None
