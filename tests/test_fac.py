"""FAC end to end on CPU at toy sizes: the loop runs, learns something finite, vmaps over
seeds, and resumes bitwise."""

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import jax
import numpy as np
import pytest

from fac_jax import AgentConfig, TrainConfig, make_train, preset
from fac_jax import config as C
from fac_jax import runner
from mjx_envs.names import ACTION_SIZE

TINY = TrainConfig(task="drawer-open", num_envs=2, seed_frames=8, replay_size=400,
                   eval_episodes=2, success_buffer_episodes=4, frames=48, eval_every_frames=24,
                   agent=AgentConfig(batch_size=8, hidden_dim=32, feature_dim=8))


def test_bad_configs_fail_before_compile():
    for cfg, msg in [
        (dataclasses.replace(TINY, agent=dataclasses.replace(TINY.agent, utd=0.25)), "whole number"),
        (C.replace_path(TINY, "prior.policy", "expert+flip"), "unknown corruption"),
        (dataclasses.replace(TINY, obs_type="rgb"), "obs_type must be"),
        (C.replace_path(TINY, "agent.reward", "dense"), "agent.reward"),
        (C.replace_path(TINY, "agent.encoder_dtype", "float16"), "encoder_dtype"),
        (C.replace_path(TINY, "agent.encoder_conv", "fft"), "encoder_conv must be one of"),
    ]:
        with pytest.raises(ValueError, match=msg):
            make_train(cfg)
    with pytest.raises(ValueError, match="unknown preset"):
        preset("sac")
    with pytest.raises(ValueError, match="unknown config field"):
        C.replace_path(TINY, "agent.lambda", 1.0)


def test_presets_and_methods_set_the_paper_baselines():
    from fac_jax.methods import train_config

    d = train_config("drqv2")
    assert d.agent.reward == "env" and d.prior.policy == "none" and not d.agent.use_success_buffer
    assert not d.agent.layernorm_mlp
    assert train_config("drqv2-success").agent.reward == "success"
    assert train_config("fac", "no-value-prior") == preset("no-value-prior")
    assert preset("no-value-prior").prior.value == "none"
    assert C.config_from_dict(dataclasses.asdict(preset("real-robot"))) == preset("real-robot")


@pytest.fixture(scope="module")
def tiny_vmapped():
    init, iterate, _ = make_train(TINY, runs=3)
    keys = jax.random.split(jax.random.key(0), 2)
    keys = jax.numpy.stack([keys[0], keys[0], keys[1]])  # seeds A, A, B
    ts = jax.jit(init)(keys)
    ts, m = jax.jit(iterate, static_argnums=1)(ts, 8)
    return ts, jax.device_get(m)


def test_vmapped_runs_reset_lazily_across_runs():
    """`runs=R` resets under a real lax.cond whose condition is taken across runs, and
    trains exactly as with resets on every step, across episode ends (and the seed frames'
    end: 70 iterations of 2 envs pass TINY's seed frames)."""
    keys = jax.random.split(jax.random.key(3), 2)
    out = {}
    for lazy in (False, True):
        init, iterate, _ = make_train(TINY, runs=2, lazy_resets=lazy)
        ts = jax.jit(init)(keys)
        step = lambda t: iterate(t, 70)  # noqa: E731  (past one episode: 62 agent steps)
        out[lazy] = jax.device_get(jax.jit(step)(ts)[1]), str(jax.make_jaxpr(step)(ts))
    (m0, jaxpr0), (m1, jaxpr1) = out[False], out[True]
    assert jaxpr1.count("cond[") > jaxpr0.count("cond[")
    # the learning stage's condition is taken across runs either way: a cond, not a select
    # that computes the updates of every seed-frame iteration
    assert "cond[" in jaxpr0
    assert (m1["episodes_done"].sum(axis=1) >= 2).all()  # every run finished its first episodes
    for k in m0:
        np.testing.assert_array_equal(m1[k], m0[k], err_msg=k)


def test_loop_runs_updates_and_fills_buffers(tiny_vmapped):
    ts, m = tiny_vmapped
    assert (m["updated"][:, -1] == 1).all() and (m["updated"][:, 0] == 0).all()  # seed frames
    for k in ("critic_loss", "actor_loss", "l_reg", "q"):
        assert np.isfinite(m[k]).all(), k
    assert (m["l_reg"][:, -1] > 0).all()  # the expert prior regularizes the actor
    assert (np.asarray(ts.replay.size) == 8).all() and (np.asarray(ts.agent_steps) == 8).all()


def test_vmapped_seeds_differ_and_repeat(tiny_vmapped):
    ts, m = tiny_vmapped
    w = jax.tree.leaves(ts.agent.actor)[0]
    np.testing.assert_array_equal(np.asarray(w[0]), np.asarray(w[1]))  # same seed, same run
    assert not np.allclose(np.asarray(w[0]), np.asarray(w[2]))
    np.testing.assert_array_equal(m["critic_loss"][0], m["critic_loss"][1])


def test_resume_ends_where_the_uninterrupted_run_does(tmp_path):
    full, cut = tmp_path / "full", tmp_path / "cut"
    rows = runner.train_to_dir(TINY, str(full), video=False, progress=False)
    runner.train_to_dir(TINY, str(cut), video=False, progress=False, stop_after_chunks=1)  # "killed"
    with pytest.raises(FileExistsError):
        runner.train_to_dir(TINY, str(cut), video=False, progress=False)
    old = json.loads((cut / "config.json").read_text())
    old["obs"] = old.pop("obs_type")  # a run written before obs was renamed obs_type
    del old["agent"]["encoder_conv"]  # and before encoder_conv was added
    (cut / "config.json").write_text(json.dumps(old))
    resumed = runner.train_to_dir(TINY, str(cut), resume=True, video=False, progress=False)
    assert [r["frames"] for r in rows] == [r["frames"] for r in resumed] == [24, 48]
    for a, b in zip(rows, resumed):
        for k in ("eval_success_rate", "eval_return", "critic_loss", "actor_loss", "reward"):
            assert a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])), k
    with np.load(full / "checkpoint.npz") as x, np.load(cut / "checkpoint.npz") as y:
        for k in x.files:
            if k != "wall":
                np.testing.assert_array_equal(x[k], y[k])
    def csv_without_wall(d):  # the metrics.csv text, wall times aside
        with open(d / "metrics.csv") as f:
            return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in csv.DictReader(f)]

    assert csv_without_wall(full) == csv_without_wall(cut)  # rows before the kill: as written
    with open(full / "metrics.csv") as f:
        header = next(csv.reader(f))
    assert {"frames", "eval_success_rate", "eval_return", "wall_time_s", "critic_loss"} <= set(header)
    assert (full / "success.png").exists() and (full / "config.json").exists()


def _metrics_without_wall(d):  # the metrics.csv text, wall times aside
    with open(os.path.join(d, "metrics.csv")) as f:
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in csv.DictReader(f)]


@pytest.mark.slow
def test_sigkilled_fac_train_resumes_to_the_uninterrupted_metrics(tmp_path):
    """`fac train` killed with SIGKILL mid-run, then `fac train --resume`, writes the
    uninterrupted run's metrics.csv (wall times aside)."""
    tiny = ["--task", "drawer-open", "--num-envs", "2", "--seed-frames", "8", "--replay-size",
            "400", "--eval-episodes", "2", "--success-buffer-episodes", "4", "--frames", "2400",
            "--eval-every-frames", "24", "--agent.batch-size", "8", "--agent.hidden-dim", "32",
            "--agent.feature-dim", "8", "--no-video"]
    fac = [sys.executable, "-m", "fac_jax.cli", "train"]
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    full, cut = str(tmp_path / "full"), str(tmp_path / "cut")
    subprocess.run(fac + tiny + ["--out", full], check=True, **quiet)
    p = subprocess.Popen(fac + tiny + ["--out", cut], **quiet)
    t0 = time.time()
    while not os.path.exists(os.path.join(cut, "checkpoint.npz")) and time.time() - t0 < 300:
        assert p.poll() is None, "the run ended before it was killed"
        time.sleep(0.01)
    time.sleep(0.5)  # a few chunks more: the kill lands anywhere in a chunk or a write
    p.send_signal(signal.SIGKILL)
    assert p.wait() == -signal.SIGKILL
    written = len(_metrics_without_wall(cut))
    assert 0 < written < 100, written  # killed mid-run
    subprocess.run(fac + ["--resume", cut], check=True, **quiet)
    assert _metrics_without_wall(cut) == _metrics_without_wall(full)
    assert len(_metrics_without_wall(full)) == 100


def test_behaviour_noise_is_the_unclipped_scheduled_gaussian_as_in_drqv2():
    """`act` after the seed frames: mean + N(0, std^2), not clipped at std_clip (DrQ-v2's
    `dist.sample(clip=None)`); clipped noise would keep every |a - mean| <= 0.3."""
    from fac_jax import train as T

    cfg = dataclasses.replace(TINY, num_envs=256, seed_frames=0, replay_size=256 * 200)
    trainer = make_train(cfg)
    su, ts = trainer.setup, jax.jit(trainer.init)(jax.random.key(0))
    inp = su.prior_in(su.venv.state_obs(ts.env_state), obs=ts.env_state.obs)
    keys = tuple(jax.random.split(jax.random.key(1), 3))
    action, _, _ = T.act(su, ts, inp, 0.5, keys)
    mu = su.nets.mean_action(ts.agent, ts.env_state.obs)
    dev = np.abs(np.asarray(action - mu))[np.abs(np.asarray(action)) < 1.0]
    assert np.mean(dev > 0.3) > 0.3 and dev.max() > 0.8
    clipped = make_train(dataclasses.replace(cfg, agent=dataclasses.replace(
        cfg.agent, clip_behaviour_noise=True)))
    action, _, _ = T.act(clipped.setup, ts, inp, 0.5, keys)
    assert np.abs(np.asarray(action - mu)).max() <= 0.3 + 1e-6  # the option: clipped at 0.3


def test_prior_acts_the_first_warmup_episodes_of_all_envs():
    """`warmup_prior_episodes` N counts episodes over all envs: the prior acts env i's episode
    while fewer than N - i have ended, so the real-robot preset's 10 (the paper's warm-up: its
    first 10 trajectories) are envs 0-9's first episodes with 16 envs, not every env's."""
    from fac_jax import train as T

    assert preset("real-robot").warmup_prior_episodes == 10
    assert TrainConfig().warmup_prior_episodes == 0
    cfg = dataclasses.replace(TINY, num_envs=16, seed_frames=0, replay_size=16 * 100)
    trainer = make_train(cfg)
    su, ts = trainer.setup, jax.jit(trainer.init)(jax.random.key(0))
    inp = su.prior_in(su.venv.state_obs(ts.env_state), obs=ts.env_state.obs)
    keys = tuple(jax.random.split(jax.random.key(1), 3))
    for warmup, ended, prior_envs in ((10, 0, 10), (10, 16, 0), (16, 0, 16), (20, 16, 4)):
        s = dataclasses.replace(su, cfg=dataclasses.replace(cfg, warmup_prior_episodes=warmup))
        action, prior_a, _ = T.act(s, ts.replace(episodes=jax.numpy.int32(ended)), inp, 0.5,
                                   keys)
        by_prior = np.all(np.asarray(action) == np.asarray(prior_a), axis=1)
        np.testing.assert_array_equal(by_prior, np.arange(16) < prior_envs,
                                      err_msg=f"N={warmup}, {ended} ended")


def test_warmup_pretrains_the_actor_on_successful_prior_demos():
    from fac_jax.agent import HParams, Networks
    from fac_jax.warmup import pretrain_actor
    from fac_jax.methods import train_config

    cfg = train_config("drqv2-warmup")
    assert cfg.agent.pretrain_demos == 10 and cfg.agent.beta == 0.0
    nets = Networks(TINY.agent, pixels=False, action_dim=ACTION_SIZE)
    agent = nets.init(jax.random.key(0), jax.numpy.zeros(39), HParams.from_config(TINY.agent))
    rng = np.random.default_rng(0)
    obs = jax.numpy.asarray(rng.uniform(-1, 1, (6 * 10, 39)), jax.numpy.float32)
    acts = jax.numpy.tanh(obs[:, :4])
    ep_id = jax.numpy.repeat(jax.numpy.arange(6), 10)
    won = (ep_id % 2 == 0).astype(jax.numpy.float32)  # episodes 0, 2, 4 succeeded
    trained, m = pretrain_actor(nets, agent, (obs, acts, ep_id, won, 6), 2, 200, 1e-3,
                                jax.random.key(1))
    assert int(m["warmup_demos"]) == 2  # only the first two successes are used
    err = lambda ag, sel: float(np.mean(np.square(  # noqa: E731
        np.asarray(nets.mean_action(ag, obs[sel]) - acts[sel]))))
    demo_rows = np.asarray(ep_id) < 3  # episodes 0 and 2 (and 1, a failure, ignored)
    assert err(trained, demo_rows) < 0.5 * err(agent, demo_rows)
