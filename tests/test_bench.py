"""fac_jax.bench: what `fac bench env` and `fac bench train` time and count, at toy sizes on
the CPU, and their refusals of bad input before anything compiles."""

import pytest

from fac_jax import cli


def test_bench_train_times_iterations_that_update():
    """Fewer iterations than the replay's minimum: the warm-up repeats until updates run, and
    the updates timed are counted from the metrics."""
    from fac_jax import config as C
    from fac_jax.bench import bench_train

    cfg = C.TrainConfig(task="drawer-close", num_envs=2, eval_episodes=2, frames=2000,
                        success_buffer_episodes=2,
                        agent=C.AgentConfig(hidden_dim=16, feature_dim=8, batch_size=8))
    out = bench_train(cfg, runs=1, iterations=2)
    assert out["timed_updates"] == 2 * round(cfg.agent.utd * cfg.num_envs) > 0
    # both rates from one timing: frames per update is the iteration's (2 envs x repeat 2, 1)
    assert out["frames_per_s"] / out["updates_per_s"] == pytest.approx(
        cfg.num_envs * cfg.action_repeat / round(cfg.agent.utd * cfg.num_envs))


def test_bench_env_of_vmapped_copies_both_reset_modes():
    from fac_jax.bench import bench_env

    outs = [bench_env("drawer-close", 2, impl="cpu", steps=3, runs=2, lazy_resets=lazy)
            for lazy in (False, True)]
    assert [o["resets"] for o in outs] == ["every step", "lazy"]
    assert all(o["runs"] == 2 and o["timed_steps"] == 3 for o in outs)
    with pytest.raises(ValueError, match="runs must be >= 1"):
        bench_env("drawer-close", 2, impl="cpu", runs=0)


def test_profile_train_of_vmapped_runs(tmp_path):
    """--profile of 2 vmapped runs: traced, and the per-update split counts both runs."""
    from fac_jax import config as C
    from fac_jax.bench import profile_train

    cfg = C.TrainConfig(task="drawer-close", num_envs=2, eval_episodes=2, frames=2000,
                        success_buffer_episodes=2,
                        agent=C.AgentConfig(hidden_dim=16, feature_dim=8, batch_size=8))
    out = profile_train(cfg, iterations=2, trace_dir=str(tmp_path), runs=2)
    assert out["runs"] == 2 and out["updates_per_iteration"] == round(cfg.agent.utd * 2)
    assert "trace" in out
    assert out["runs_of_100k_frames_per_hour"] == pytest.approx(
        2 * 3600 / out["s_for_100k_frames"])
    assert any(tmp_path.rglob("*.xplane.pb"))  # the trace was written


def test_bench_train_rejects_bad_input_before_compiling(tmp_path):
    assert cli.main(["bench", "train", "--task", "drawer-opn"]) == 2
    assert cli.main(["bench", "train", "--set", "agent.utd=0.3"]) == 2
    assert cli.main(["bench", "train", "--profile", str(tmp_path), "--profile-runs", "0"]) == 2
    assert not any(tmp_path.iterdir())  # refused before anything was written
    assert cli.main(["bench", "train", "--runs", "1", "0"]) == 2
