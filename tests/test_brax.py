"""Our tasks under Brax: the env API and its training wrappers, `first_success` as the
success-at-any-step count, and Brax's PPO and SAC through `fac sweep` (tiny sizes, CPU)."""

import csv
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brax.envs.wrappers import training as brax_training

import mjx_envs
import priors
from fac_jax.sweep import Grid, Variant, run_grid
from fac_jax import cli
from fac_jax.brax_train import BraxConfig, validate_brax
from mjx_envs.base import METRIC_KEYS
from mjx_envs.brax import brax_env, register_envs


def test_brax_env_api_and_registry():
    from brax import envs

    env = brax_env("drawer-close", impl="cpu")
    assert (env.observation_size, env.action_size, env.backend) == (39, 4, "cpu")
    s = jax.jit(env.reset)(jax.random.key(0))
    s = jax.jit(env.step)(s, jnp.zeros(4))
    assert s.obs.shape == (39,) and s.pipeline_state is not None
    assert set(s.metrics) == set(METRIC_KEYS) | {"first_success"}
    register_envs()
    register_envs()  # again is harmless
    assert isinstance(envs.get_environment("door-open", impl="cpu"), type(env))
    with pytest.raises(ValueError, match="state observations only"):
        brax_env("drawer-close", obs_type="pixels")


def test_first_success_counts_each_succeeding_episode_once_under_brax_wrappers():
    """The expert succeeds early and stays successful: per-step success sums to many, its
    first_success to exactly 1 per episode, also after Brax's auto-reset."""
    task, n, horizon = "drawer-close", 2, 120
    raw = brax_env(task, action_repeat=2, impl="cpu")
    assert raw.episode_length == 63  # 125 env steps
    env = brax_training.wrap(raw, episode_length=horizon // 2, action_repeat=1)
    expert, tid = priors.make_policy("expert", task), mjx_envs.task_id(task)

    def body(s, k):
        a, _ = priors.act(expert, priors.prior_input(s.obs, tid), None, k)
        s = env.step(s, a)
        return s, (s.metrics["success"], s.metrics["first_success"], s.done)

    s = env.reset(jax.random.split(jax.random.PRNGKey(1), n))  # raw keys, as Brax uses
    steps = 2 * horizon // 2  # two episodes of horizon env steps at action repeat 2
    _, (succ, first, done) = jax.jit(lambda s: jax.lax.scan(
        body, s, jax.random.split(jax.random.key(2), steps)))(s)
    succ, first, done = map(np.asarray, (succ, first, done))
    ends = np.flatnonzero(done[:, 0]) + 1
    assert list(ends) == [horizon // 2, horizon]
    for e in range(n):
        for lo, hi in ((0, ends[0]), (ends[0], ends[1])):
            won = succ[lo:hi, e].max()
            assert first[lo:hi, e].sum() == won, (e, lo)  # 1 if the episode succeeded, else 0
    assert succ.sum() > first.sum() > 0  # success lasts many steps, is counted once


def test_brax_config_errors_name_the_field():
    with pytest.raises(ValueError, match="algo must be"):
        validate_brax(BraxConfig(algo="ddpg"))
    with pytest.raises(ValueError, match="multiple of ppo.num_envs"):
        validate_brax(BraxConfig(ppo=BraxConfig().ppo.__class__(num_envs=100)))
    assert cli.main(["train", "--method", "brax-ppo", "--task", "hammer-time"]) == 2


def test_a_brax_run_takes_its_train_configs_run_fields(capsys):
    """A sweep's Brax run: every RunConfig field from the run's TrainConfig; `fac train
    --method brax-*` alone: Brax's own budget where no flag sets it."""
    import dataclasses

    from fac_jax.brax_train import STANDALONE_BUDGET, from_train_config
    from fac_jax.config import RunConfig, TrainConfig

    cfg = TrainConfig(task="door-open", impl="cpu", action_repeat=1, frames=512,
                      eval_every_frames=256, eval_episodes=2, seed=7)
    b = from_train_config(cfg, "sac", {"sac.num_envs": 4})
    for f in dataclasses.fields(RunConfig):
        assert getattr(b, f.name) == getattr(cfg, f.name), f.name
    assert (b.algo, b.sac.num_envs) == ("sac", 4)
    with pytest.raises(SystemExit):
        cli.main(["train", "--method", "brax-ppo", "--help"])
    shown = " ".join(capsys.readouterr().out.replace("│", " ").split())  # tyro's boxes unwrapped
    assert all(f"(default: {n})" in shown for n in STANDALONE_BUDGET.values()), shown


TINY_PPO = {"ppo.num_envs": 8, "ppo.batch_size": 8, "ppo.num_minibatches": 2,
            "ppo.unroll_length": 4, "ppo.policy_hidden": (16,), "ppo.value_hidden": (16,)}
TINY_SAC = {"sac.num_envs": 4, "sac.batch_size": 16, "sac.grad_updates_per_step": 2,
            "sac.min_replay_size": 64, "sac.max_replay_size": 2000, "sac.hidden": (16,)}


def test_brax_ppo_and_sac_in_a_sweep_write_fac_metrics(tmp_path):
    grid = Grid("brax", (Variant("Brax PPO", overrides=TINY_PPO, method="brax-ppo"),
                         Variant("Brax SAC", overrides=TINY_SAC, method="brax-sac")),
                tasks=("drawer-close",), seeds=1, frames=512,
                base={"impl": "cpu", "eval_every_frames": 256, "eval_episodes": 2})
    out = run_grid(grid, str(tmp_path), progress=False)
    assert out["complete"] and out["programs_run"] == 2
    again = run_grid(grid, str(tmp_path), progress=False)  # done runs are found, not rerun
    assert again["programs_run"] == 0
    for name in ("drawer-close--Brax_PPO--s1", "drawer-close--Brax_SAC--s1"):
        with open(os.path.join(tmp_path, "runs", name, "metrics.csv")) as f:
            rows = list(csv.DictReader(f))
        assert [int(r["frames"]) for r in rows][0] == 0 and int(rows[-1]["frames"]) >= 512
        for r in rows:
            assert 0 <= float(r["eval_success_rate"]) <= 1
            assert np.isfinite(float(r["eval_return"]))
        walls = [float(r["wall_time_s"]) for r in rows]  # the clock of one run: it only grows
        assert walls == sorted(walls) and walls[-1] > walls[0]
    with open(os.path.join(tmp_path, "summary.csv")) as f:
        variants = {r["variant"] for r in csv.DictReader(f)}
    assert variants == {"Brax PPO", "Brax SAC"}
    # pixel sweeps leave the Brax variants out
    from fac_jax.sweep import expand
    assert expand(grid, extra={"obs_type": "pixels"}) == []
