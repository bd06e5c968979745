import jax
import jax.numpy as jnp
import pytest

import mjx_envs
from tests.conftest import compiled


@pytest.mark.parametrize("kwargs, msg", [
    (dict(task="drawer-opn"), "unknown task"),
    (dict(task="drawer-open", obs_type="rgb"), "obs_type must be"),
    (dict(task="drawer-open", impl="cuda"), "impl must be"),
    (dict(task="drawer-open", obs_type="pixels", impl="jax"), "needs impl='cpu' or 'warp'"),
    (dict(task="drawer-open", frictionless=True), "unsupported option"),
])
def test_make_rejects_bad_input(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        mjx_envs.make(**kwargs)


def test_task_names_accept_v3_suffix():
    assert mjx_envs.canonical_task("drawer-open-v3") == "drawer-open"
    assert set(mjx_envs.TASKS) >= {"drawer-open", "drawer-close"}


def test_make_vec_rejects_bad_sizes():
    with pytest.raises(ValueError, match="num_envs"):
        mjx_envs.make_vec("drawer-open", 0)
    with pytest.raises(ValueError, match="frame_stack"):
        mjx_envs.make_vec("drawer-open", 2, frame_stack=0)


def test_wrong_action_shape_fails_before_compile():
    env, reset, _ = compiled("drawer-open")
    s = reset(jax.random.key(0))
    with pytest.raises(ValueError, match="action must have shape"):
        jax.eval_shape(env.step, s, jnp.zeros(3))


@pytest.mark.parametrize("argv, msg", [
    (["bench", "env", "--impl", "cpu", "--num-envs", "-3", "--steps", "1"], "num_envs must be"),
    (["train", "--resume", "/nonexistent/run"], "no run there"),
    (["bench", "train", "--set", "agent.lr=abc", "--runs"], "agent.lr must be float"),
    (["sweep", "policy-noise", "--set", "num_envs=2.5", "--out", "OUT"], "num_envs must be int"),
])
def test_cli_bad_input_is_one_line(argv, msg, capsys, tmp_path):
    from fac_jax import cli

    argv = [str(tmp_path / "sweep") if a == "OUT" else a for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and "Traceback" not in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "sweep").exists()  # nothing written for refused input


def test_cli_is_quiet_about_warp_modules_unless_verbose():
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "fac_jax.cli", "bench", "env", "--impl", "warp",
           "--num-envs", "1", "--steps", "1"]
    quiet = subprocess.run(cmd, capture_output=True, text=True, check=True)
    assert "Module" not in quiet.stdout + quiet.stderr and '"env_steps_per_s"' in quiet.stdout
    loud = subprocess.run(cmd + ["--verbose"], capture_output=True, text=True, check=True)
    assert "Module" in loud.stdout + loud.stderr


def test_fac_train_loads_warp_only_where_the_run_uses_it():
    import dataclasses

    from fac_jax import cli
    from fac_jax.config import TrainConfig

    state_cpu = TrainConfig(impl="cpu")
    assert not cli._uses_warp(state_cpu, video=False)  # the README's first command
    assert cli._uses_warp(state_cpu, video=True)  # the video renders with Warp
    assert cli._uses_warp(dataclasses.replace(state_cpu, obs_type="pixels"), video=False)
    assert cli._uses_warp(dataclasses.replace(state_cpu, impl="warp"), video=False)


def test_a_grid_whose_priors_miss_mt10_tasks_names_them_before_compiling(tmp_path, capsys):
    from fac_jax import cli
    from fac_jax.sweep import load_grid
    from fac_jax.sweep.programs import expand

    out = tmp_path / "sweep"
    assert cli.main(["sweep", "success-noise", "--tasks", "mt10", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    # every variant values with the state VIP, trained on the paper's eight (the learned
    # success classifier too misses these tasks; the first refusal of a variant is named)
    assert len(err.splitlines()) == 1 and "variant 'learned'" in err and "vip-state" in err
    for task in ("reach", "push", "pick-place", "peg-insert-side", "window-open"):
        assert task in err
    assert not out.exists()
    runs = expand(load_grid("experiments/grids/mt10_extra.py"))  # its docstring's command
    assert {r.task for r in runs} == {"window-open", "reach", "push", "pick-place",
                                      "peg-insert-side"}
