"""Pacing strategies side by side: a ride's finish time, average and normalised power and the
W' balance left at the finish, the numbers the solve page puts next to each other for the
optimal plan, the best constant power and a self-paced ride."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacinglab.analysis.traces import RideTrace

NP_WINDOW_S = 30
"""Normalised power's rolling window (Coggan's definition: 30 s)."""


@dataclass(frozen=True)
class StrategySummary:
    """One strategy: `name` (optimal, constant-power, self-paced), `label` for a person, and
    its ride's numbers; None where the ride lacks the channel (a recording without power)."""

    name: str
    label: str
    total_time_s: float
    average_power_w: float | None
    normalised_power_w: float | None
    w_finish_j: float | None
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "label": self.label,
            "total_time_s": self.total_time_s,
            "average_power_w": self.average_power_w,
            "normalised_power_w": self.normalised_power_w,
            "w_finish_j": self.w_finish_j,
            "warnings": list(self.warnings),
        }


def summarise(trace: RideTrace, *, name: str, label: str) -> StrategySummary:
    """The summary of one ride (`StrategySummary`), with a warning when its W' balance
    (Eq. 10) finishes below zero (`negative_finish_warning`)."""
    w_finish_j = None if trace.w_j is None else float(trace.w_j[-1])
    warning = negative_finish_warning(w_finish_j, label)
    return StrategySummary(
        name=name,
        label=label,
        total_time_s=trace.total_time_s,
        average_power_w=average_power_w(trace),
        normalised_power_w=normalised_power_w(trace),
        w_finish_j=w_finish_j,
        warnings=() if warning is None else (warning,),
    )


def negative_finish_warning(w_finish_j: float | None, label: str) -> str | None:
    """The warning of a ride whose W' balance finishes below zero, None otherwise.

    The balance of Eq. (10) cannot go below zero for the athlete it models: the power limit of
    Eq. (5) falls to CP as the tank empties. A recorded ride that ends below zero was harder
    than the profile allows, so its CP or AWC is too low (or the power meter reads high), and
    the ride's W' numbers say little until the profile is fitted again.
    """
    if w_finish_j is None or w_finish_j >= 0.0:
        return None
    return (
        f"{label}: W' balance finishes at {w_finish_j / 1000:.1f} kJ, below empty, so the ride "
        "was harder than the athlete's profile allows: CP or AWC is likely set too low (or the "
        "power meter reads high); fit them again from a recent test"
    )


def average_power_w(trace: RideTrace) -> float | None:
    """Work over time, Σ P_i·Δt_i / Σ Δt_i (power is the mean over each interval), W."""
    if trace.power_w is None:
        return None
    seconds = np.diff(trace.time_s)
    total_s = float(seconds.sum())
    if total_s <= 0:
        return None
    return float(np.dot(trace.power_w, seconds) / total_s)


def normalised_power_w(trace: RideTrace, *, window_s: int = NP_WINDOW_S) -> float | None:
    """Normalised power: the power sampled each second, its `window_s` rolling mean, and the
    fourth root of the mean fourth power of that (Coggan). A ride shorter than the window has
    no rolling mean: its average power stands for it. At a constant power it is that power;
    otherwise it is above the average (the power mean inequality)."""
    if trace.power_w is None:
        return None
    elapsed_s = trace.time_s - trace.time_s[0]
    seconds = np.arange(0.5, float(elapsed_s[-1]), 1.0)
    if seconds.size < window_s:
        return average_power_w(trace)
    interval = np.clip(
        np.searchsorted(elapsed_s, seconds, side="right") - 1, 0, trace.power_w.size - 1
    )
    each_second_w = trace.power_w[interval]
    rolling_w = np.convolve(each_second_w, np.full(window_s, 1.0 / window_s), mode="valid")
    return float(np.mean(rolling_w**4) ** 0.25)
