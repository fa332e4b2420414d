"""An athlete's calibration tests as trainer workouts (`pacinglab.plans.lab_workouts`), for the
athletes a user may see."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy.orm import Session

from pacinglab.athletes import service as athletes_service
from pacinglab.errors import FieldError
from pacinglab.users.models import User

P_GET_HINT = (
    "set p_get_w, the power at the gas exchange threshold of a ramp test with gas exchange "
    "(GET /athletes/{id}/protocols/ramp), in the athlete's profile: PATCH /athletes/{id}"
)
"""How to get a missing P_GET, in the API's actions."""


@dataclass(frozen=True)
class ProtocolDownload:
    """A protocol file: its bytes or text, media type, file name in ASCII and with the
    athlete's name as given (`protocol_file_names`), the FTP it assumes, and its warnings
    (`Protocol.warnings`: a recovery that refills the tank)."""

    body: str | bytes
    media_type: str
    file_name: str
    original_name: str
    ftp_note: str | None
    warnings: tuple[str, ...] = ()


def protocol_file_names(
    athlete: str, name: str, extension: str, *, recovery: str, recovery_min: int
) -> tuple[str, str]:
    """The file names of protocol `name` for the athlete called `athlete`, ASCII and as given
    (`pacinglab.plans.names.athlete_download_names`): `<athlete>_<name>.<extension>`, an
    interval test with its recovery and minutes, "zoe-brule_interval-80w-15min.zwo" and
    "Zoë Brûlé_interval-80w-15min.zwo"; "zoe-brule_3mt.fit"."""
    from pacinglab.plans.names import athlete_download_names

    variant = f"-{recovery}-{recovery_min}min" if name == "interval" else ""
    return athlete_download_names(athlete, f"{name}{variant}.{extension}")


def protocol_download(
    *,
    db_session: Session,
    user: User,
    athlete_id: int,
    name: str,
    fmt: str,
    recovery: str = "80w",
    recovery_min: int = 2,
) -> ProtocolDownload:
    """Protocol `name` (3mt, interval, ramp) for the athlete, in format `fmt` (fit, zwo, erg,
    mrc). NotFound when `user` cannot see the athlete; FieldError for an interval test at
    0.9get or midway without p_get_w, saying how to set it, at the query's `recovery` (the
    athlete's profile is not part of the request; 80w needs no P_GET), for an unknown
    protocol at the path's `name`, for another input the protocol cannot take at its query
    parameter, and for ERG or MRC of a protocol with an all-out step at `format`."""
    from pacinglab.plans.lab_workouts import PROTOCOL_MEDIA, protocol_file, protocol_for

    athlete = athletes_service.get(db_session=db_session, user=user, athlete_id=athlete_id)
    profile = athletes_service.profile_of(athlete)
    try:
        protocol = protocol_for(
            name,
            cp_w=profile.cp_w,
            awc_j=profile.awc_j,
            p_get_w=profile.p_get_w,
            recovery=recovery,
            recovery_min=recovery_min,
            p_get_hint=P_GET_HINT.replace("{id}", str(athlete_id)),
            recovery_a=profile.recovery_a,
            recovery_b_w=profile.recovery_b_w,
        )
        body = protocol_file(protocol, fmt)
    except FieldError as error:
        if error.loc == ("name",):
            raise FieldError(str(error), loc=("name",), part="path") from None
        loc = ("recovery",) if error.loc == ("p_get_w",) else error.loc
        raise FieldError(str(error), loc=loc, part="query") from None
    media_type, extension = PROTOCOL_MEDIA[fmt]
    file_name, original_name = protocol_file_names(
        athlete.name, name, extension, recovery=recovery, recovery_min=recovery_min
    )
    ftp = f"FTP = CP = {protocol.critical_power_w:.0f} W" if fmt in ("zwo", "mrc") else None
    return ProtocolDownload(body, media_type, file_name, original_name, ftp, protocol.warnings)
