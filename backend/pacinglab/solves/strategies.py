"""A done solve's strategies side by side: the optimal plan, the best constant power on the
same course and day (`pacinglab.solver.baselines`) and, when one is chosen, a self-paced ride
(a `ride` lab test of the athlete), each with its finish time, average and normalised power
and W' left at the finish, its power, speed and W' balance along the course, and the optimal
plan's per-km table."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from pacinglab.blobs import BlobStore
from pacinglab.errors import InputError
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
    from pacinglab.analysis.strategies import summarise
    from pacinglab.analysis.traces import RideTrace
    from pacinglab.solver.baselines import constant_power_within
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
    if request.from_distance_m > 0:
        notes.append(
            "no best constant power: the solve re-plans from "
            f"{request.from_distance_m / 1000:.2f} km, and a constant power rides from the start"
        )
    else:
        try:
            baseline, note = constant_power_within(
                request.problem,
                max_avg_power_w=request.max_avg_power_w,
                target_time_s=request.target_time_s,
            )
            traces["constant-power"] = RideTrace.from_simulation(baseline.simulation)
            labels["constant-power"] = constant_power_label(baseline)
            notes += [] if note is None else [note]
        except InputError as error:
            notes.append(f"no best constant power: {error}")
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


def constant_power_label(baseline: Any) -> str:
    """The constant-power column's name: the best constant power, or the one held to the
    solve's bound (`pacinglab.solver.baselines.constant_power_within`)."""
    if baseline.limited_by == "target_time":
        return f"Constant power within the target ({baseline.power_w:.0f} W)"
    if baseline.limited_by == "average_power_cap":
        return f"Constant power at the cap ({baseline.power_w:.0f} W)"
    return LABELS["constant-power"]


def _listed(values: Any) -> list[float] | None:
    """An array as a list, None where the trace lacks the channel."""
    return None if values is None else values.tolist()
