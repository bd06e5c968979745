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


def test_parallel_bench_counts_every_process_over_the_shared_window():
    from experiments.parallel_bench import aggregate

    a = {"timed_frames": 100, "timed_start_unix": 10.0, "timed_end_unix": 11.0,
         "frames_per_s": 100.0}
    b = {"timed_frames": 100, "timed_start_unix": 10.5, "timed_end_unix": 12.0,
         "frames_per_s": 200 / 3}
    out = aggregate([a, b])
    assert out["frames_per_s_total"] == 100.0 and out["window_s"] == 2.0  # 200 frames in 2 s
    assert out["windows_overlap"] and out["processes"] == 2
    late = dict(b, timed_start_unix=11.5)  # started after a ended: not side by side
    assert not aggregate([a, late])["windows_overlap"]


def test_parallel_bench_refuses_bad_input_before_any_worker(capsys):
    from experiments.parallel_bench import main

    assert main(["--processes", "0"]) == 2
    assert main(["--set", "agent.hidden_dimm=3"]) == 2
    err = capsys.readouterr().err
    assert "counts >= 1" in err and "hidden_dimm" in err


@pytest.mark.slow
def test_parallel_bench_times_two_processes_together(capsys):
    from experiments.parallel_bench import main

    tiny = ["num_envs=2", "eval_episodes=2", "success_buffer_episodes=2", "agent.hidden_dim=16",
            "agent.feature_dim=8", "agent.batch_size=8"]
    assert main(["--processes", "2", "--iterations", "3", "--set", *tiny]) == 0
    import json

    (line,) = [json.loads(x) for x in capsys.readouterr().out.splitlines() if x.startswith("{")]
    assert line["processes"] == 2 and line["windows_overlap"]
    assert line["frames_per_s_total"] > 0 and len(line["frames_per_s_each"]) == 2
