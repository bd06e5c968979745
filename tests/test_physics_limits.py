"""Warp's fixed buffers hold what the tasks need: expert episodes of every task run without a
dropped contact or constraint row (Warp's overflow flags), and C-engine peaks stay within half
of each task's buffers (the headroom `max_contacts` promises)."""

import pytest

import mjx_envs
from experiments.physics_limits import cpu_peaks, warp_flags


@pytest.mark.slow
def test_expert_episodes_never_overflow_warp_buffers():
    for task in mjx_envs.TASKS:
        r = warp_flags(task, episodes=2, policies=("expert",))["expert"]
        assert r["success"] == 1.0, task
        assert r["nefc"] == r["broadphase"] == r["narrowphase"] == 0.0, (task, r)
        assert r["nefc_peak"] <= mjx_envs.make(task, impl="cpu").njmax, task


def test_cpu_peaks_leave_headroom():
    for task in ("drawer-close", "door-open"):
        env = mjx_envs.make(task, impl="cpu")
        for policy, r in cpu_peaks(task, episodes=4).items():
            assert 0 < r["ncon"] <= env.spec.max_contacts / 2, (task, policy, r)
            assert r["nefc"] <= env.njmax / 2, (task, policy, r)


def test_render_check_compares_frames_pixel_by_pixel():
    import numpy as np

    from experiments.render_check import compare, montage

    a = np.zeros((2, 4, 4, 3), np.uint8)
    b = a.copy()
    assert compare(a, b) == {"mean_abs_diff": 0.0, "frac_pixels_off_32": 0.0}
    b[0, 0, 0, 1] = 200  # one pixel of 32, one channel
    out = compare(a, b)
    assert out["frac_pixels_off_32"] == pytest.approx(1 / 32, abs=1e-4)
    assert out["mean_abs_diff"] == pytest.approx(200 / a.size, abs=1e-3)
    frames = np.arange(2 * 3 * 2 * 2 * 3, dtype=np.uint8).reshape(2, 3, 2, 2, 3)
    img = montage(frames)
    assert img.shape == (4, 6, 3)
    np.testing.assert_array_equal(img[2:, 2:4], frames[1, 1])
