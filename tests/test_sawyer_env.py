"""The Meta-World Sawyer host env (`mjx_envs.sawyer.make_sawyer_vec`): interface, semantics as
`make_vec` (action repeat, horizon, auto-reset, success), use inside jit + lax.scan, errors,
and a tiny `make_train(cfg, envs=...)` run."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
import priors
from mjx_envs.base import METRIC_KEYS
from mjx_envs.sawyer import make_sawyer_vec

pytest.importorskip("metaworld")


def _expert(task):
    prior = priors.make_policy("expert", task)
    tid = mjx_envs.task_id(task)
    return lambda obs: priors.act(prior, priors.prior_input(obs, tid), (), jax.random.key(0))[0]


def test_interface_and_shapes():
    env = make_sawyer_vec("drawer-close-v3", 2)
    assert (env.num_envs, env.horizon, env.action_repeat, env.obs_type) == (2, 125, 2, "state")
    assert env.observation_shape == (39,) and env.action_size == 4 and env.frame_stack == 3
    assert make_sawyer_vec("button-press-topdown", 1).horizon == 175
    assert make_sawyer_vec("drawer-close", 1, horizon=7, action_repeat=3).horizon == 7
    s = jax.jit(env.reset)(jax.random.key(0))
    obs = np.asarray(s.obs)
    assert obs.shape == (2, 39) and obs.dtype == np.float32
    np.testing.assert_array_equal(obs[:, :18], obs[:, 18:36])  # previous = current at reset
    assert np.all(np.abs(obs[:, 36:39]).sum(-1) > 0.1)  # goal visible
    assert set(s.metrics) == set(METRIC_KEYS)
    assert np.all(np.asarray(s.done) == 0) and np.all(np.asarray(s.metrics["success"]) == 0)
    s2 = jax.jit(env.step)(s, jnp.zeros((2, 4)))
    assert s2.obs.shape == (2, 39) and s2.reward.shape == (2,) and s2.done.shape == (2,)
    assert np.all(np.isfinite(np.asarray(s2.reward))) and np.all(np.asarray(s2.reward) >= 0)
    assert np.asarray(s2.info["steps"]).tolist() == [2, 2]
    for k in ("final_obs", "episode_return", "episode_success", "rng", "truncation"):
        assert k in s2.info
    # same key -> same episodes; another key -> other draws
    again = np.asarray(jax.jit(env.reset)(jax.random.key(0)).obs)
    np.testing.assert_array_equal(again, obs)
    other = np.asarray(jax.jit(env.reset)(jax.random.key(1)).obs)
    assert not np.allclose(other[:, 4:7], obs[:, 4:7])


def test_action_repeat_matches_single_steps():
    """One agent step with repeat 2 = two env steps of repeat 1 (reward summed, success any)."""
    one = make_sawyer_vec("button-press-topdown", 2, action_repeat=1, seed=3)
    two = make_sawyer_vec("button-press-topdown", 2, action_repeat=2, seed=3)
    key = jax.random.key(5)
    s1, s2 = one.reset(key), two.reset(key)
    np.testing.assert_array_equal(np.asarray(s1.obs), np.asarray(s2.obs))
    a = jnp.array([[0.3, 0.5, -0.2, 1.0], [-0.4, 0.9, 0.1, -1.0]])
    s1a = one.step(s1, a)
    s1b = one.step(s1a, a)
    s2a = two.step(s2, a)
    np.testing.assert_allclose(np.asarray(s2a.obs), np.asarray(s1b.obs), atol=1e-6)
    np.testing.assert_allclose(np.asarray(s2a.reward),
                               np.asarray(s1a.reward) + np.asarray(s1b.reward), rtol=1e-5)
    np.testing.assert_array_equal(
        np.asarray(s2a.metrics["success"]),
        np.maximum(np.asarray(s1a.metrics["success"]), np.asarray(s1b.metrics["success"])))


def test_auto_reset_and_final_obs():
    """Horizon 3 with repeat 2: the 2nd agent step runs 1 env step and ends the episode."""
    env = make_sawyer_vec("drawer-close", 2, horizon=3, action_repeat=2)
    step = jax.jit(env.step)
    s0 = jax.jit(env.reset)(jax.random.key(2))
    a = jnp.tile(jnp.array([[0.0, 1.0, 0.0, 0.0]]), (2, 1))
    s1 = step(s0, a)
    assert np.all(np.asarray(s1.done) == 0) and np.asarray(s1.info["steps"]).tolist() == [2, 2]
    np.testing.assert_array_equal(np.asarray(s1.info["final_obs"]), np.asarray(s1.obs))
    s2 = step(s1, a)
    assert np.all(np.asarray(s2.done) == 1) and np.all(np.asarray(s2.info["truncation"]) == 1)
    assert np.asarray(s2.info["steps"]).tolist() == [0, 0]
    final, new = np.asarray(s2.info["final_obs"]), np.asarray(s2.obs)
    # the true last obs: the hand moved on in +y from the previous obs; the new obs is a reset
    assert np.all(final[:, 1] > np.asarray(s1.obs)[:, 1])
    np.testing.assert_array_equal(new[:, :18], new[:, 18:36])
    assert not np.allclose(final, new)
    np.testing.assert_allclose(np.asarray(s2.info["episode_return"]),
                               np.asarray(s1.reward) + np.asarray(s2.reward), rtol=1e-5)
    assert np.all(np.asarray(s2.info["running_return"]) == 0)
    s3 = step(s2, a)  # a fresh episode runs on
    assert np.all(np.asarray(s3.done) == 0)
    np.testing.assert_array_equal(np.asarray(s3.info["episode_return"]),
                                  np.asarray(s2.info["episode_return"]))


def test_expert_succeeds_in_jit_scan_and_state_continues():
    """Our JAX expert prior inside jit + lax.scan on Meta-World's Sawyer: success flag and
    episode_success as Meta-World reports them; the State carries on across jitted calls."""
    task = "drawer-close"
    env = make_sawyer_vec(task, 2)
    act = _expert(task)

    def body(s, _):
        s = env.step(s, act(s.obs))
        return s, (s.metrics["success"], s.done, s.info["episode_success"])

    roll = jax.jit(lambda s: jax.lax.scan(body, s, None, length=40))
    s = jax.jit(env.reset)(jax.random.key(0))
    s, (succ, done, _) = roll(s)
    succ = np.asarray(succ)
    assert succ[0].max() == 0 and np.all(succ.max(0) == 1) and np.asarray(done).sum() == 0
    s, (_, done, ep_succ) = roll(s)  # 80 agent steps > 63 per episode: one auto-reset
    done, ep_succ = np.asarray(done), np.asarray(ep_succ)
    assert np.all(done.sum(0) == 1) and np.all(ep_succ[-1] == 1)
    assert set(np.unique(succ)) <= {0.0, 1.0}


def test_errors():
    with pytest.raises(ValueError, match="state observations only"):
        make_sawyer_vec("drawer-close", 2, obs_type="pixels")
    with pytest.raises(ValueError, match="unknown Meta-World task"):
        make_sawyer_vec("drawer-shut", 2)
    with pytest.raises(ValueError, match="num_envs"):
        make_sawyer_vec("drawer-close", 0)
    env = make_sawyer_vec("drawer-close", 2)
    with pytest.raises(ValueError, match="cannot be vmapped"):
        jax.vmap(env.reset)(jax.random.split(jax.random.key(0), 3))
    s = env.reset(jax.random.key(0))
    with pytest.raises(ValueError, match="actions must have shape"):
        env.step(s, jnp.zeros((3, 4)))
    with pytest.raises(ValueError, match="cannot be vmapped"):
        jax.vmap(env.step, in_axes=(None, 0))(s, jnp.zeros((2, 2, 4)))
    s1 = env.step(s, jnp.zeros((2, 4)))
    with pytest.raises(Exception, match="stale"):  # s is older than the envs
        jax.block_until_ready(env.step(s, jnp.zeros((2, 4))))
    env.step(s1, jnp.zeros((2, 4)))  # the newest state still steps


@pytest.mark.slow
def test_make_train_on_host_env():
    """A tiny FAC run on the Sawyer host env: finite metrics, updates happen, evaluation runs;
    vmapping over runs is refused."""
    import fac_jax
    from fac_jax.config import AgentConfig, TrainConfig

    cfg = TrainConfig(task="drawer-close", obs_type="state", num_envs=2, eval_episodes=2, frames=64,
                      seed_frames=0, eval_every_frames=64, replay_size=2000,
                      success_buffer_episodes=4,
                      agent=AgentConfig(hidden_dim=32, feature_dim=16, batch_size=16, utd=1.0))
    mk = lambda n: make_sawyer_vec(cfg.task, n, action_repeat=cfg.action_repeat)  # noqa: E731
    init, iterate, evaluate = fac_jax.make_train(cfg, envs=(mk(2), mk(2)))
    ts = jax.jit(init)(jax.random.key(0))
    ts, m = jax.jit(iterate, static_argnums=1)(ts, 10)
    m = jax.device_get(m)
    for k, v in m.items():
        assert np.all(np.isfinite(np.asarray(v))), k
    assert m["updated"].sum() > 0
    ev = jax.device_get(jax.jit(evaluate)(ts, jax.random.key(1)))
    assert 0.0 <= float(ev["eval_success_rate"]) <= 1.0 and np.isfinite(ev["eval_return"])
    ts, _ = jax.jit(iterate, static_argnums=1)(ts, 2)  # continues from the returned state
    with pytest.raises(ValueError, match="envs hold"):
        fac_jax.make_train(dataclasses.replace(cfg, eval_episodes=3), envs=(mk(2), mk(2)))
    with pytest.raises(ValueError, match="hold one run.s envs"):
        fac_jax.make_train(cfg, runs=2, envs=(mk(2), mk(2)))
    init2, _, _ = fac_jax.make_train(cfg, envs=(mk(2), mk(2)))
    with pytest.raises(ValueError, match="cannot be vmapped"):  # a vmap of your own
        jax.vmap(init2)(jax.random.split(jax.random.key(0), 2))
