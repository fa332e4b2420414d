"""The 1 Hz resampling that W' balance and the fits rely on."""

import numpy as np

from pacinglab.io.series import ActivitySeries, power_1hz


def test_power_1hz_fills_pauses_with_zero_and_starts_at_first_record():
    # Records at 10.0, 11.0, 12.5 and then a 3 s pause before 16.0 (elapsed from 10.0: 0,1,2.5,6).
    series = ActivitySeries(
        time_s=np.array([0.0, 1.0, 2.5, 6.0]),
        power_w=np.array([100.0, np.nan, 300.0, 400.0]),
        source_format="csv",
    )
    time_s, power_w = power_1hz(series)
    np.testing.assert_array_equal(time_s, [0, 1, 2, 3, 4, 5, 6])
    # second 1 is a NaN sample, seconds 3-5 have no sample: both count as 0 W
    np.testing.assert_array_equal(power_w, [100, 0, 300, 0, 0, 0, 400])
