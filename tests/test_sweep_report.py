"""fac_jax.sweep.report's device time, from the program times in each run's status.json."""

import pytest


def test_device_time_counts_programs_side_by_side_once():
    from fac_jax.sweep.report import device_seconds

    # two 3-run programs of 100 s, the second starting 50 s into the first, one device: 150 s
    a = [(100 / 3, 1, (0.0, 100.0))] * 3
    b = [(100 / 3, 1, (50.0, 150.0))] * 3
    assert device_seconds(a + b) == pytest.approx(150.0)
    assert device_seconds(a + [(100 / 3, 1, (200.0, 300.0))]) == pytest.approx(200.0)
    # a status file without the times (older sweeps): each run's wall time, summed
    assert device_seconds(a + [(100 / 3, 1, (None, None))] * 3) == pytest.approx(200.0)
