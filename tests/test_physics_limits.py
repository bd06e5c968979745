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
