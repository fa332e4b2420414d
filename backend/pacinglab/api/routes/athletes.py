"""Athletes: a coach's athletes, their profiles (athlete.json keys) and the history of them."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query, Response, status

from pacinglab.api.deps import CurrentUser, SessionDep
from pacinglab.api.etag import NOT_MODIFIED, ETagRoute
from pacinglab.api.links import located, set_location
from pacinglab.api.pagination import Page, PageDep, page_of
from pacinglab.api.params import AthleteId
from pacinglab.api.problems import error_responses
from pacinglab.athletes import service as athletes_service
from pacinglab.athletes.protocols import protocol_download
from pacinglab.athletes.schemas import (
    AthleteCreate,
    AthleteProfileChanges,
    AthleteRead,
    ParameterChangeRead,
)
from pacinglab.plans.lab_workouts import RECOVERY_MINUTES
from pacinglab.plans.names import content_disposition

router = APIRouter(
    prefix="/athletes",
    tags=["athletes"],
    route_class=ETagRoute,
    responses=error_responses(401, 500),
)


@router.get(
    "",
    response_model=Page[AthleteRead],
    responses={**NOT_MODIFIED, **error_responses(422)},
    summary="List athletes",
)
def list_athletes(user: CurrentUser, db_session: SessionDep, page: PageDep) -> Page[AthleteRead]:
    """The athletes you can see, by name: a coach's own athletes, or an athlete user's own."""
    rows = athletes_service.list_athletes(
        db_session=db_session, user=user, limit=page.limit, offset=page.offset
    )
    return page_of(rows, AthleteRead.model_validate)


@router.post(
    "",
    response_model=AthleteRead,
    status_code=status.HTTP_201_CREATED,
    responses={**located(201, "the athlete"), **error_responses(403, 409, 422)},
    summary="Add an athlete",
)
def create_athlete(
    body: AthleteCreate, user: CurrentUser, db_session: SessionDep, response: Response
) -> AthleteRead:
    """A new athlete of yours (coaches only). `profile` holds the athlete.json keys (cp_w and
    awc_j at least). Their own account, which sees this athlete, comes by invitation:
    `POST /athletes/{id}/invitations`."""
    athlete = athletes_service.create(
        db_session=db_session, user=user, name=body.name, profile=body.profile
    )
    set_location(response, f"/athletes/{athlete.id}")
    return AthleteRead.model_validate(athlete)


@router.get(
    "/{athlete_id}",
    response_model=AthleteRead,
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="Read an athlete",
)
def read_athlete(athlete_id: AthleteId, user: CurrentUser, db_session: SessionDep) -> AthleteRead:
    """An athlete and their profile."""
    return AthleteRead.model_validate(
        athletes_service.get(db_session=db_session, user=user, athlete_id=athlete_id)
    )


@router.patch(
    "/{athlete_id}",
    response_model=AthleteRead,
    responses=error_responses(403, 404, 422),
    summary="Change an athlete's profile",
)
def update_athlete(
    athlete_id: AthleteId, body: AthleteProfileChanges, user: CurrentUser, db_session: SessionDep
) -> AthleteRead:
    """Change profile keys by hand (the athlete's coach only); each changed number is added
    to the history. The whole profile is validated again, so a change that does not fit the
    rest (recovery_b_w at or above cp_w, say) is refused."""
    athlete = athletes_service.update_profile(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        changes=body.model_dump(exclude_unset=True),
    )
    return AthleteRead.model_validate(athlete)


@router.delete(
    "/{athlete_id}",
    status_code=status.HTTP_204_NO_CONTENT,
    responses=error_responses(403, 404, 422),
    summary="Delete an athlete",
)
def delete_athlete(athlete_id: AthleteId, user: CurrentUser, db_session: SessionDep) -> Response:
    """Delete an athlete with their lab tests, solves and history (the coach only)."""
    athletes_service.delete(db_session=db_session, user=user, athlete_id=athlete_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.get(
    "/{athlete_id}/history",
    response_model=Page[ParameterChangeRead],
    responses={**NOT_MODIFIED, **error_responses(404, 422)},
    summary="An athlete's parameter history",
)
def read_history(
    athlete_id: AthleteId,
    user: CurrentUser,
    db_session: SessionDep,
    page: PageDep,
    key: Annotated[str | None, Query(description="Only this profile key, e.g. cp_w.")] = None,
) -> Page[ParameterChangeRead]:
    """Every value each profile number has had, newest first, and where it came from
    (`source`): `manual` typed in, `lab_test` a lab test's fit (`lab_test_id`), `default`
    never given (the profile's default, or none)."""
    rows = athletes_service.history(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        key=key,
        limit=page.limit,
        offset=page.offset,
    )
    return page_of(rows, ParameterChangeRead.model_validate)


PROTOCOL_DESCRIPTION = """A calibration test for the athlete as a trainer workout, as
`pacinglab protocol` writes it (same access as reading the athlete):

* `3mt`: the 3-minute all-out test, after a 10 min warm-up;
* `interval`: one of the paper's nine interval tests (Fig. 4): 10 min warm-up, 2 min at
  CP4 = CP + AWC/240 (the power that spends AWC in 4 min; the paper prints AWC/240, the part
  above CP), the recovery at `recovery` (80w: 80 W, 0.9get: 0.9·P_GET, midway: midway between
  P_GET and CP) for `recovery_min` (2, 6 or 15) minutes, then 3 min all-out. 0.9get and midway
  need `p_get_w` in the athlete's profile (422 at `recovery` saying how to set it otherwise);
  80w needs none. Where the athlete's profile has the recovery model (`recovery_a`,
  `recovery_b_w`, Eq. 4) and the recovery refills the 2 min at CP4's deficit (AWC/2) before it
  ends, the test cannot tell the recovery apart: the file's description, the recovery step's
  cue and the `PacingLab-Notes` header warn with the figures;
* `ramp`: 3 min at 100 W, then 1-min steps of 25 W up to 1.6·CP and an open step to
  exhaustion (FIT: open duration and target; ZWO: a FreeRide), or in ERG and MRC the steps up
  to 2·CP ("stop when you can no longer hold the target"); then a cool-down.

`format`: `fit` (FIT workout, application/vnd.ant.fit), `zwo` (Zwift, application/xml), `erg`
and `mrc` (text/plain), as an attachment named for the athlete, `<athlete>_<name>.<format>` (an
interval test with its recovery and minutes: `zoe-brule_interval-80w-15min.zwo`), the athlete's
name as given in `filename*` (RFC 6266). ERG and MRC set the trainer's power, so they cannot
hold a 3-minute all-out effort: `3mt` and `interval` as `erg` or `mrc` are refused (422 at
`format`, saying to take `fit` or `zwo`, or how to ride it in level or slope mode). ZWO and MRC
powers are fractions of FTP written with FTP = CP: the file's description and the
`PacingLab-FTP` header say so. 422 for an unknown protocol or format."""


@router.get(
    "/{athlete_id}/protocols/{name}",
    responses={
        **NOT_MODIFIED,
        200: {
            "description": "The protocol as an attachment, in the format asked for.",
            "headers": {
                "PacingLab-FTP": {
                    "description": "ZWO and MRC: the FTP their fractions are of (FTP = CP).",
                    "schema": {"type": "string"},
                },
                "PacingLab-Notes": {
                    "description": "interval: the warning, with its figures, of a recovery "
                    "that refills the tank on the athlete's recovery model.",
                    "schema": {"type": "string"},
                },
            },
            "content": {
                media: {"schema": {"type": "string"}}
                for media in ("application/vnd.ant.fit", "application/xml", "text/plain")
            },
        },
        **error_responses(404, 422),
    },
    summary="Download a test protocol as a trainer workout",
    description=PROTOCOL_DESCRIPTION,
)
def read_protocol(
    athlete_id: AthleteId,
    name: Annotated[
        Literal["3mt", "interval", "ramp"],
        Path(
            description="3mt, interval or ramp. interval at recovery 0.9get or midway needs "
            "p_get_w in the athlete's profile (see `recovery`)."
        ),
    ],
    user: CurrentUser,
    db_session: SessionDep,
    format_: Annotated[
        Literal["fit", "zwo", "erg", "mrc"],
        Query(
            alias="format",
            description="fit, zwo, erg or mrc. erg and mrc set the trainer's power and cannot "
            "hold an all-out effort: for 3mt and interval they are refused (422).",
        ),
    ],
    recovery: Annotated[
        Literal["80w", "0.9get", "midway"],
        Query(
            description="interval: the recovery power (80 W, 0.9·P_GET, midway P_GET–CP). "
            "0.9get and midway need p_get_w in the athlete's profile: for an athlete without "
            "it they are refused (422, saying how to set it); 80w needs none."
        ),
    ] = "80w",
    recovery_min: Annotated[
        int,
        Query(
            description="interval: the recovery's minutes, 2, 6 or 15.",
            json_schema_extra={"enum": list(RECOVERY_MINUTES)},
        ),
    ] = 2,
) -> Response:
    download = protocol_download(
        db_session=db_session,
        user=user,
        athlete_id=athlete_id,
        name=name,
        fmt=format_,
        recovery=recovery,
        recovery_min=recovery_min,
    )
    headers = {
        "Content-Disposition": content_disposition(download.file_name, download.original_name)
    }
    if download.ftp_note is not None:
        headers["PacingLab-FTP"] = download.ftp_note
    if download.warnings:
        headers["PacingLab-Notes"] = " ".join(download.warnings)
    return Response(download.body, media_type=download.media_type, headers=headers)
