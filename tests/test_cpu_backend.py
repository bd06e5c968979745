"""MuJoCo's C engine backend (`impl="cpu"`): same physics as Warp, pure, batched, deterministic."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
import priors

STEPS = 12


def _expert_rollout(task: str, impl: str, actions=None):
    """2 resets of `task` stepped STEPS times (vmapped), by the JAX expert acting on this
    backend's observations, or by `actions` [STEPS, 2, 4] if given. -> (obs, actions)."""
    env = mjx_envs.make(task, impl=impl, max_worlds=2)
    prior = priors.make_policy("expert", task)
    tid = mjx_envs.task_id(task)

    def run(key):
        s = jax.vmap(env.reset)(jax.random.split(key, 2))
        carry = priors.init_carry(prior, priors.prior_input(s.obs, tid))

        def body(c, x):
            s, carry = c
            a, carry = priors.act(prior, priors.prior_input(s.obs, tid), carry, x[0])
            a = a if actions is None else x[1]
            s = jax.vmap(env.step)(s, a)
            return (s, carry), (s.obs, a)

        xs = (jax.random.split(jax.random.key(1), STEPS),
              jnp.zeros((STEPS, 2, 4)) if actions is None else actions)
        return jax.lax.scan(body, (s, carry), xs)[1]

    return jax.device_get(jax.jit(run)(jax.random.key(7)))


def test_cpu_trajectories_match_warp_for_every_task():
    """The first STEPS expert steps of every task, same actions on both backends: the hand, the
    gripper and the objects agree closely (float32 Warp vs the C engine in float64)."""
    for task in mjx_envs.TASKS:
        obs_cpu, actions = _expert_rollout(task, "cpu")
        obs_warp, _ = _expert_rollout(task, "warp", actions=jnp.asarray(actions))
        assert np.abs(obs_cpu[-1, :, :3] - obs_cpu[0, :, :3]).max() > 0.01, task  # it moved
        np.testing.assert_allclose(obs_cpu, obs_warp, atol=3e-3, err_msg=task)


def test_cpu_vec_is_pure_deterministic_and_vmaps_over_runs():
    """A jitted scan over a VecEnv gives the same bits twice; two runs vmapped in one program
    (the callback gets the runs x envs batch in one call) equal each run alone."""
    v = mjx_envs.make_vec("drawer-open", 3, impl="cpu", horizon=8, lazy_reset=False)

    def rollout(key):
        s = v.reset(key)

        def body(s, k):
            s = v.step(s, jax.random.uniform(k, (3, 4), minval=-1.0, maxval=1.0))
            return s, (s.obs, s.reward, s.done)

        return jax.lax.scan(body, s, jax.random.split(key, 6))[1]  # one reset, at step 4

    keys = jax.random.split(jax.random.key(0), 2)
    one = jax.jit(rollout)
    a, b = jax.device_get(one(keys[0])), jax.device_get(one(keys[0]))
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert np.asarray(a[2]).sum() == 3  # every env reset once
    both = jax.device_get(jax.jit(jax.vmap(rollout))(keys))
    for r in range(2):
        alone = jax.device_get(one(keys[r]))
        for x, y in zip(alone, both):
            np.testing.assert_array_equal(x, y[r])


def test_cpu_divergence_is_caught():
    """A state the C engine refuses (MuJoCo resets it with a bad-qpos warning) and one that
    blows up are both reported as diverged, with the last good observation and no NaN."""
    env = mjx_envs.make("drawer-open", impl="cpu")
    s = jax.jit(env.reset)(jax.random.key(0))
    step = jax.jit(env.step)
    for bad in (s.data.replace(qpos=s.data.qpos.at[0].set(jnp.nan)),
                s.data.replace(qvel=s.data.qvel.at[0].set(1e9))):
        s2 = step(s.replace(data=bad), jnp.zeros(4))
        assert float(s2.metrics["diverged"]) == 1.0 and float(s2.done) == 1.0
        np.testing.assert_array_equal(np.asarray(s2.obs), np.asarray(s.obs))
        assert float(s2.reward) == 0.0
    ok = step(s, jnp.zeros(4))
    assert float(ok.metrics["diverged"]) == 0.0


def test_cpu_pixels_match_warp_rendering():
    """C-engine poses rendered by Warp: the same picture as the Warp backend's."""
    imgs = {}
    for impl in ("cpu", "warp"):
        v = mjx_envs.make_vec("door-open", 2, impl=impl, obs_type="pixels", horizon=4)
        s = jax.jit(v.reset)(jax.random.key(0))
        s = jax.jit(v.step)(s, jnp.tile(jnp.array([[0.0, 1.0, -0.5, -1.0]]), (2, 1)))
        imgs[impl] = np.asarray(s.obs).astype(int)
    assert imgs["cpu"].std() > 5
    diff = np.abs(imgs["cpu"] - imgs["warp"])
    assert (diff > 10).mean() < 1e-3, (diff > 10).mean()


def test_unknown_impl_lists_choices():
    with pytest.raises(ValueError, match="'cpu', 'jax', 'warp'"):
        mjx_envs.make("drawer-open", impl="mujoco")
