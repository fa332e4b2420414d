"""What-if runs: how many seconds small changes of the athlete or the day are worth, queued
here and computed by the job queue, as `pacinglab whatif` computes them.

The paths are under `/solves/whatif`, a literal segment beside `/solves/{solve_id}`: this
router is included before the solves router, and the solve ids are whole numbers, so
`whatif` never names a solve."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep, SettingsDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.params import WhatIfId
from pacinglab.api.problems import error_responses
from pacinglab.api.schemas import WhatIfCreate
from pacinglab.whatifs import service as whatifs_service
from pacinglab.whatifs.schemas import WhatIfRead

router = APIRouter(
    prefix="/solves/whatif",
    tags=["what-ifs"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.post(
    "",
    response_model=WhatIfRead,
    status_code=status.HTTP_202_ACCEPTED,
    responses={
        **located(202, "the what-if run, its progress and table"),
        **error_responses(403, 404, 422, 429),
    },
    summary="Ask for a what-if table",
)
def create_whatif(
    body: WhatIfCreate,
    user: CurrentUser,
    db_session: SessionDep,
    settings: SettingsDep,
    response: Response,
) -> WhatIfRead:
    """Queue the base solve of one of your athletes on a course you can see (coaches only),
    with `options` as for `POST /solves`, and one solve per change of `vary` (`KEY=CHANGE`:
    an athlete-file key or `headwind_mps`, changed by a percentage such as `-2%` or by a step
    in the key's unit such as `-1`); without `vary`, ±2 % of cda_m2, mass_kg, cp_w, awc_j,
    crr and air_density_kg_m3 and ±1 m/s of headwind_mps. Poll `GET /solves/whatif/{id}` for
    `status`, `progress` and `rows_done`. Every change is checked now: a bad one is a 422
    whose `errors[0].loc` is `["body", "vary", index]` and whose detail lists the keys. 429
    with `Retry-After` when you already have `PACINGLAB_MAX_QUEUED_PER_COACH` jobs queued."""
    row = whatifs_service.create(
        db_session=db_session,
        user=user,
        athlete_id=body.athlete_id,
        course_id=body.course_id,
        options=body.options.model_dump(),
        vary=body.changes(),
        max_queued=settings.max_queued_per_coach,
    )
    set_location(response, f"/solves/whatif/{row.id}")
    return WhatIfRead.model_validate(row)


@router.get(
    "/{whatif_id}",
    response_model=WhatIfRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read a what-if run",
)
def read_whatif(whatif_id: WhatIfId, user: CurrentUser, db_session: SessionDep) -> WhatIfRead:
    """A what-if run: `status` (queued, running, done, failed, cancelled), `progress` from 0
    to 1 (the base solve and each row), `rows_done` of `rows_total`, `error` when it failed,
    and once done `result`: `base_time_s` and one row per change (`parameter`, `change`,
    `value`, `total_time_s`, `delta_s`), as `pacinglab whatif --json` prints it, with `worth`,
    what one step of each key is worth in words."""
    return WhatIfRead.model_validate(
        whatifs_service.get(db_session=db_session, user=user, whatif_id=whatif_id)
    )


@router.delete(
    "/{whatif_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 422),
    summary="Cancel a what-if run, or delete it",
)
def cancel_whatif(whatif_id: WhatIfId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Cancel a queued or running what-if run (the athlete's coach only): 204, its `status` is
    now `cancelled`, the row stays, and the job stops after the row it is solving without
    writing a table. A done, failed or cancelled run is deleted."""
    whatifs_service.cancel_or_delete(db_session=db_session, user=user, whatif_id=whatif_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
