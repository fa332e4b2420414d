"""The mode of each step of a plan.

The PMP analysis (Section VI) says the optimal power takes only the values of Eq. (34):
u_max (the limit), u_{v̇=0} (the singular arc of constant speed, Eq. 33), CP, or 0. Each step
of the solution is labelled with one of them (`mode`): `max` within 1 % of the limit,
`coast` below 1 % of CP, `cp` within 1 % of CP, `singular` when the speed changes by less than
2 % over the step, and otherwise `recover` below CP or, above it, whichever of `max` and
`singular` (the speed-holding power) is nearer.
"""

from __future__ import annotations

import numpy as np

from pacinglab.physics.dynamics import (
    power_limit_w,
)
from pacinglab.physics.parameters import Physiology

MODE_LIMIT_FRACTION = 0.01


MODE_CP_FRACTION = 0.01


MODE_SINGULAR_SPEED_FRACTION = 0.02


def classify_modes(
    power_w: np.ndarray, speed_mps: np.ndarray, w_j: np.ndarray, physiology: Physiology
) -> tuple[str, ...]:
    """The Eq. (34) mode of every step (module docstring) from its power and edge states."""
    cp = physiology.cp_w
    modes = []
    for k, u in enumerate(power_w):
        limit = power_limit_w(min(w_j[k], w_j[k + 1]), physiology)
        change = abs(speed_mps[k + 1] - speed_mps[k]) / max(
            0.5 * (speed_mps[k + 1] + speed_mps[k]), 1e-9
        )
        if u >= (1.0 - MODE_LIMIT_FRACTION) * limit:
            modes.append("max")
        elif u <= MODE_CP_FRACTION * cp:
            modes.append("coast")
        elif abs(u - cp) <= MODE_CP_FRACTION * cp:
            modes.append("cp")
        elif change <= MODE_SINGULAR_SPEED_FRACTION:
            modes.append("singular")
        elif u < cp:
            modes.append("recover")
        else:
            modes.append("max" if limit - u < u - cp else "singular")
    return tuple(modes)
