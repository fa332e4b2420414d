"""A segmented plan as a FIT workout, written with Garmin's FIT SDK (`garmin-fit-sdk`).

The file holds, in the order the FIT profile asks for a workout file:

* `file_id`: type `workout`, manufacturer `development`;
* `workout`: its name, sport `cycling`, the number of steps and the plan's description;
* one `workout_step` per segment: `duration_type = distance` with `duration_value` in
  centimetres (the profile's `duration_distance` sub-field has scale 100), `target_type = power`
  with `target_value = 0` and the range as custom targets, `custom_target_value_low/high` =
  watts + 1000 (the FIT convention: custom power values up to 1000 are % of FTP, above it watts
  + 1000), whole watts; a short name and the cue as `notes`.

Strings are cut to the 254 bytes a FIT string field holds.
"""

from __future__ import annotations

from datetime import UTC, datetime

from garmin_fit_sdk import FIT_EPOCH_S, Encoder
from garmin_fit_sdk.profile import Profile

from pacinglab.plans.formats import description
from pacinglab.plans.segments import SegmentPlan

FIT_WATTS_OFFSET = 1000
"""Custom power targets above this are watts + 1000 (FIT profile, workout_step)."""

FIT_STRING_BYTES = 254
"""A FIT string field holds 255 bytes with its terminating zero."""

CENTIMETRES_PER_METRE = 100


def _fit_string(text: str) -> str:
    """`text` cut to `FIT_STRING_BYTES` of UTF-8, never inside a character."""
    return text.encode("utf-8")[:FIT_STRING_BYTES].decode("utf-8", errors="ignore")


def step_name(index: int, kind: str, end_m: float) -> str:
    """A workout step's name as a head unit shows it: "3 climb to km 7.4"."""
    return f"{index + 1} {kind} to km {end_m / 1000:.1f}"


def fit_workout_bytes(plan: SegmentPlan, *, created: datetime | None = None) -> bytes:
    """The FIT workout file of `plan` (module docstring); `created` (default: now) is its
    `time_created`."""
    moment = created or datetime.now(tz=UTC)
    number = Profile["mesg_num"]
    encoder = Encoder()
    encoder.write_mesg(
        {
            "mesg_num": number["FILE_ID"],
            "type": "workout",
            "manufacturer": "development",
            "product": 0,
            "time_created": int(moment.timestamp()) - FIT_EPOCH_S,
        }
    )
    encoder.write_mesg(
        {
            "mesg_num": number["WORKOUT"],
            "wkt_name": _fit_string(plan.name or "pacing plan"),
            "sport": "cycling",
            "sub_sport": "generic",
            "num_valid_steps": len(plan.segments),
            "wkt_description": _fit_string(description(plan)),
        }
    )
    for index, segment in enumerate(plan.segments):
        encoder.write_mesg(
            {
                "mesg_num": number["WORKOUT_STEP"],
                "message_index": index,
                "wkt_step_name": _fit_string(step_name(index, segment.kind, segment.end_m)),
                "duration_type": "distance",
                "duration_value": round(segment.length_m * CENTIMETRES_PER_METRE),
                "target_type": "power",
                "target_value": 0,
                "custom_target_value_low": round(segment.power_low_w) + FIT_WATTS_OFFSET,
                "custom_target_value_high": round(segment.power_high_w) + FIT_WATTS_OFFSET,
                "intensity": "warmup" if segment.kind == "start" else "active",
                "notes": _fit_string(segment.cue),
            }
        )
    return encoder.close()
