"""A done solve's strategies side by side: the optimal plan, the best constant power on the
same course and day (`pacinglab.solver.baselines`) and, when one is chosen, a self-paced ride
(a `ride` lab test of the athlete), each with its finish time, average and normalised power
and W' left at the finish, its power, speed and W' balance along the course, and the optimal
plan's per-km table."""

from __future__ import annotations

import math
from typing import Any

from sqlalchemy.orm import Session

from pacinglab.blobs import BlobStore
from pacinglab.db.base import json_safe
from pacinglab.solver.baselines import LIMITS
from pacinglab.solves import service as solves_service
from pacinglab.solves.comparison import recorded_ride
from pacinglab.text import clock_text
from pacinglab.users.models import User

LABELS = {
    "optimal": "Optimal",
    "constant-power": "Best constant power",
    "self-paced": "Self-paced ride",
}


def strategies_of(
    *,
    db_session: Session,
    blob_store: BlobStore,
    user: User,
    solve_id: int,
    ride_test_id: int | None = None,
) -> dict[str, Any]:
    """The strategies document of a done solve (module docstring).

    NotFound when `user` cannot see the solve (or the ride); Conflict while it is not done;
    InputError for a ride that is not one of this course by the solve's athlete. A solve that
    re-plans from mid-course, or a course no constant power rides, has no constant-power
    strategy: `notes` says why.
    """
    from pacinglab.analysis.ride_summary import summarise
    from pacinglab.analysis.traces import RideTrace
    from pacinglab.physics.simulate import constant_power_plan
    from pacinglab.solver.result import PacingSolution

    solve = solves_service.get_done(
        db_session=db_session, user=user, solve_id=solve_id, then="compare its strategies"
    )
    solution = PacingSolution.from_dict(solve.result, source=f"the result of solve {solve_id}")
    traces = {"optimal": RideTrace.from_solution(solution)}
    labels = dict(LABELS)
    if solution.constraint.get("target_time_s") is not None:
        labels["optimal"] = f"Optimal within {clock_text(solution.constraint['target_time_s'])}"
    elif solution.constraint.get("max_avg_power_w") is not None:
        labels["optimal"] = f"Optimal at {solution.constraint['max_avg_power_w']:g} W or less"
    notes = []
    if ride_test_id is not None:
        traces["self-paced"] = recorded_ride(
            db_session=db_session,
            blob_store=blob_store,
            user=user,
            solve=solve,
            ride_test_id=ride_test_id,
        )
    request = solves_service.request_of(db_session=db_session, solve_id=solve_id)
    found = stored_constant_power(db_session=db_session, solve=solve, request=request)
    if found.get("power_w") is None:
        notes.append(found["note"])
    else:
        ride = request.problem.ride(
            constant_power_plan(request.problem.course, float(found["power_w"])),
            enforce_power_limit=False,
        )
        traces["constant-power"] = RideTrace.from_simulation(ride)
        labels["constant-power"] = constant_power_label(found["limited_by"], found["power_w"])
        notes += [] if found.get("note") is None else [found["note"]]
    order = [name for name in LABELS if name in traces]
    return {
        "solve_id": solve.id,
        "strategies": [
            {
                **summarise(traces[name], name=name, label=labels[name]).to_dict(),
                "distance_m": traces[name].distance_m.tolist(),
                "power_w": _listed(traces[name].power_w),
                "speed_mps": _listed(traces[name].speed_mps),
                "w_j": _listed(traces[name].w_j),
            }
            for name in order
        ],
        "km_splits": [
            {
                "distance_m": split.distance_m,
                "time_s": split.time_s,
                "w_j": split.w_j,
                "mean_power_w": split.mean_power_w,
                "mean_speed_mps": split.mean_speed_mps,
                "modes": list(split.modes),
            }
            for split in solution.km_splits()
        ],
        "notes": notes,
    }


def constant_power_label(limited_by: str, power_w: float) -> str:
    """The constant-power column's name: the best constant power, or the one held to the
    solve's bound (`pacinglab.solver.baselines.constant_power_within`)."""
    if limited_by == "target_time":
        return f"Constant power within the target ({power_w:.0f} W)"
    if limited_by == "average_power_cap":
        return f"Constant power at the cap ({power_w:.0f} W)"
    return LABELS["constant-power"]


def stored_constant_power(*, db_session: Session, solve: Any, request: Any) -> dict[str, Any]:
    """The solve's best constant power as stored when its job ended
    (`solves_service.constant_power_document`); for a solve done before, or a stored one
    that no longer reads, found now and kept, once."""
    stored = solve.constant_power
    if _reads(stored):
        return stored
    found = solves_service.constant_power_document(request)
    solve.constant_power = json_safe(found)
    db_session.flush()
    return found


def _reads(stored: Any) -> bool:
    """Whether a stored constant power is one `constant_power_document` wrote."""
    if not isinstance(stored, dict):
        return False
    note = stored.get("note")
    if note is not None and not isinstance(note, str):
        return False
    power = stored.get("power_w")
    if power is None:
        return isinstance(note, str)
    return (
        isinstance(power, int | float)
        and not isinstance(power, bool)
        and math.isfinite(power)
        and power >= 0.0
        and stored.get("limited_by") in LIMITS
    )


def _listed(values: Any) -> list[float] | None:
    """An array as a list, None where the trace lacks the channel."""
    return None if values is None else values.tolist()
