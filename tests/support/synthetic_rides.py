"""Rides recorded from a known model: 1 Hz samples of a time-domain integration of Eq. (9)."""

import numpy as np

from pacinglab.io.series import ActivitySeries
from pacinglab.physics.parameters import GRAVITY_M_S2, Physiology, Rider

from support.subjects import TABLE_II
from support.writers import write_fit

METRES_PER_DEGREE = 111_319.490793  # along the equator of WGS84: 2π·6378137 m / 360

HILLS_M = (15.0, 8.0)

RIDER = Rider(total_mass_kg=78.0, cda_m2=0.30, crr=0.005)
"""The replay tests' rider: 78 kg with the bike, CdA 0.30 m², Crr 0.005."""
PHYSIOLOGY = Physiology(**{k: TABLE_II[14][k] for k in ("cp_w", "awc_j", "alpha_per_s")})
"""Table II subject 14 without the recovery terms, the replay tests' physiology."""
SMOOTHING_M = 5.0  # the recorded elevation is exact: keep the course's hills at full height


def elevation_m(s, hills_m=HILLS_M):
    """A rolling road: waves of 30 m and 16 m from crest to trough (grades within ±8 %)."""
    return hills_m[0] * np.sin(2 * np.pi * s / 3000.0) + hills_m[1] * np.sin(2 * np.pi * s / 1100.0)


def grade_sin(s, hills_m=HILLS_M):
    slope = hills_m[0] * 2 * np.pi / 3000.0 * np.cos(2 * np.pi * s / 3000.0)
    slope += hills_m[1] * 2 * np.pi / 1100.0 * np.cos(2 * np.pi * s / 1100.0)
    return slope  # dh/ds along the road = sin θ


def simulated_ride(
    rider: Rider, duration_s: int = 1800, seed: int = 0, hills_m=HILLS_M, steady_w=None, v0=8.0
):
    """1 Hz samples of a ride integrated in time by RK4 at 0.02 s (Eq. 9, calm air).

    Power changes every 30 s between 180 and 400 W (a range of speeds, so CdA and Crr separate).
    Recorded power is the mean over the past second, exact here since power steps on whole
    seconds. Returns time, power, speed, altitude, distance.
    """
    rng = np.random.default_rng(seed)
    steps = rng.uniform(180.0, 400.0, size=duration_s // 30 + 1)
    if steady_w is not None:
        steps[:] = steady_w
    m, g = rider.total_mass_kg, GRAVITY_M_S2

    def accel(s, v, p):
        sin_t = grade_sin(s, hills_m)
        cos_t = np.sqrt(1 - sin_t**2)
        force = p / v - m * g * (sin_t + rider.crr * cos_t)
        force -= 0.5 * rider.air_density_kg_m3 * rider.cda_m2 * v * v
        return force / rider.effective_mass_kg

    h = 0.02
    s, v = 0.0, v0
    out = [(0.0, steps[0], v, elevation_m(0.0, hills_m), 0.0)]
    for second in range(duration_s):
        p = steps[second // 30]
        for _ in range(round(1 / h)):
            k1s, k1v = v, accel(s, v, p)
            k2s, k2v = v + h / 2 * k1v, accel(s + h / 2 * k1s, v + h / 2 * k1v, p)
            k3s, k3v = v + h / 2 * k2v, accel(s + h / 2 * k2s, v + h / 2 * k2v, p)
            k4s, k4v = v + h * k3v, accel(s + h * k3s, v + h * k3v, p)
            s += h / 6 * (k1s + 2 * k2s + 2 * k3s + k4s)
            v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        out.append((second + 1.0, p, v, elevation_m(s, hills_m), s))
    return tuple(np.array(column) for column in zip(*out, strict=True))


def with_stop(time_s, power_w, speed_mps, altitude_m, distance_m, after_s=600, stop_s=180):
    """The 1 Hz ride with the rider standing `stop_s` seconds after `after_s`, recorder running:
    the samples keep coming at 0 W and 0 m/s, the distance does not grow, and the ride goes on
    from where it stopped. Returns time, power, speed, altitude, distance."""
    stop = np.arange(after_s + 1.0, after_s + 1.0 + stop_s)
    later = time_s > after_s

    def held(channel, value):
        return np.concatenate([channel[~later], np.full(stop.size, value), channel[later]])

    return (
        np.concatenate([time_s[~later], stop, time_s[later] + stop_s]),
        held(power_w, 0.0),
        held(speed_mps, 0.0),
        held(altitude_m, altitude_m[after_s]),
        held(distance_m, distance_m[after_s]),
    )


def write_ride_fit(path, time_s, power_w, speed_mps, altitude_m, distance_m):
    """The simulated ride as a FIT file recorded eastwards along the equator."""
    return write_fit(
        path,
        time_s,
        power_w,
        latitude_deg=np.zeros_like(distance_m),
        longitude_deg=distance_m / METRES_PER_DEGREE,
        altitude_m=altitude_m,
        speed_mps=speed_mps,
        distance_m=distance_m,
    )


def recorded(time_s, power_w, speed_mps, altitude_m, distance_m) -> ActivitySeries:
    """The simulated ride as a device records it, eastwards along the equator."""
    return ActivitySeries(
        time_s=time_s,
        power_w=power_w,
        source_format="fit",
        speed_mps=speed_mps,
        distance_m=distance_m,
        latitude_deg=np.zeros_like(distance_m),
        longitude_deg=distance_m / METRES_PER_DEGREE,
        altitude_m=altitude_m,
    )
