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

    def to_dict(self) -> dict[str, object]:
        return {
            "name": self.name,
            "label": self.label,
            "total_time_s": self.total_time_s,
            "average_power_w": self.average_power_w,
            "normalised_power_w": self.normalised_power_w,
            "w_finish_j": self.w_finish_j,
        }


def summarise(trace: RideTrace, *, name: str, label: str) -> StrategySummary:
    """The summary of one ride (`StrategySummary`)."""
    return StrategySummary(
        name=name,
        label=label,
        total_time_s=trace.total_time_s,
        average_power_w=average_power_w(trace),
        normalised_power_w=normalised_power_w(trace),
        w_finish_j=None if trace.w_j is None else float(trace.w_j[-1]),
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
