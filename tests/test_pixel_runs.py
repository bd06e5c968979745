"""Vmapped pixel runs: one render context for all runs' envs, the same results as each run
alone."""

import jax
import numpy as np
import pytest

from fac_jax import TrainConfig, make_train
from fac_jax.config import AgentConfig

TINY = TrainConfig(task="drawer-close", obs_type="pixels", num_envs=2, eval_episodes=2, frames=64,
                   seed_frames=8, replay_size=200, eval_every_frames=32,
                   success_buffer_episodes=4,
                   agent=AgentConfig(hidden_dim=32, batch_size=8, feature_dim=8))


@pytest.mark.slow
def test_two_vmapped_pixel_runs_equal_each_run_alone():
    keys = jax.random.split(jax.random.key(0), 2)
    init2, run2, eval2 = make_train(TINY, runs=2)
    init1, run1, eval1 = make_train(TINY)
    both = jax.jit(init2)(keys)
    reset_images = np.asarray(both.env_state.obs)
    both, m2 = jax.jit(lambda t: run2(t, 16))(both)  # past the seed frames: updates
    e2 = jax.jit(eval2)(both, keys)
    one_init, one_run = jax.jit(init1), jax.jit(lambda t: run1(t, 16))
    for r in range(2):
        alone = one_init(keys[r])
        np.testing.assert_array_equal(reset_images[r], np.asarray(alone.env_state.obs))  # exactly
        alone, m1 = one_run(alone)
        for k in m1:  # float rounding only: XLA orders the CPU conv gradient's sums
            # (fac_jax.conv) differently inside the per-run loop; runs that leaked into each
            # other would differ by far more
            np.testing.assert_allclose(np.asarray(m2[k][r]), np.asarray(m1[k]), rtol=1e-3,
                                       atol=1e-4, err_msg=k)
        e1 = jax.jit(eval1)(alone, keys[r])
        assert float(e1["eval_success_rate"]) == float(e2["eval_success_rate"][r])
    assert float(np.asarray(m2["critic_loss"]).max()) > 0  # updates ran


def test_one_pixel_renderer_serves_vmaps_of_any_size():
    """A VecEnv is told only its worlds: vmapped over R copies, its renderer builds a context
    of R x num_envs worlds while the vmap is traced, one per R, and reuses it."""
    import mjx_envs
    from mjx_envs.pixels import CONTEXTS

    v = mjx_envs.make_vec("drawer-close", 2, obs_type="pixels", impl="cpu", horizon=4)
    assert set(v.renderer._contexts) == {2}
    for runs in (3, 2, 3):
        s = jax.eval_shape(jax.vmap(v.reset), jax.random.split(jax.random.key(0), runs))
        assert s.obs.shape == (runs, 2, 84, 84, 9)
    assert set(v.renderer._contexts) == {2, 4, 6}
    before = CONTEXTS.created
    jax.eval_shape(jax.vmap(v.reset), jax.random.split(jax.random.key(0), 2))
    assert CONTEXTS.created == before  # the 4-world context of runs=2 is reused


@pytest.mark.slow
def test_vmapped_pixel_envs_reset_lazily_across_copies():
    """Two vmapped copies of a pixel VecEnv through an episode's end: resets and final frames
    under one cond taken across copies (`any_over_copies`) equal those computed every step."""
    import mjx_envs

    keys = jax.random.split(jax.random.key(1), 2)
    actions = jax.random.uniform(jax.random.key(2), (64, 2, 2, 4), minval=-1, maxval=1)

    def rollout(v):
        def body(s, a):
            s = v.step(s, a)
            return s, (s.obs, s.info["final_obs"], s.done, s.reward)

        one = lambda k, acts: jax.lax.scan(body, v.reset(k), acts)[1]  # noqa: E731
        return jax.jit(jax.vmap(one, in_axes=(0, 1)))(keys, actions)

    every = rollout(mjx_envs.make_vec("drawer-close", 2, obs_type="pixels", lazy_reset=False))
    lazy = rollout(mjx_envs.make_vec("drawer-close", 2, obs_type="pixels"))
    assert np.asarray(every[2]).sum() >= 4  # both copies' envs finished an episode
    for name, a, b in zip(("obs", "final_obs", "done", "reward"), every, lazy):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)


@pytest.mark.slow
def test_vmapped_warp_envs_reset_lazily_only_across_copies():
    """Warp's physics (here on the CPU) under a vmap over copies: a lax.cond reset whose
    condition were batched would become a select that Warp's batching rejects; taken across
    the copies (`any_over_copies`) it stays a cond and equals resets on every step through
    an episode's end."""
    import mjx_envs

    keys = jax.random.split(jax.random.key(1), 2)
    actions = jax.random.uniform(jax.random.key(2), (64, 2, 2, 4), minval=-1, maxval=1)

    def rollout(**kw):
        v = mjx_envs.make_vec("drawer-close", 2, impl="warp", max_worlds=4, **kw)

        def body(s, a):
            s = v.step(s, a)
            return s, (s.obs, s.done, s.reward)

        one = lambda k, acts: jax.lax.scan(body, v.reset(k), acts)[1]  # noqa: E731
        f = jax.vmap(one, in_axes=(0, 1))
        return jax.jit(f)(keys, actions), str(jax.make_jaxpr(f)(keys, actions))

    (every, _), (lazy, jaxpr) = rollout(lazy_reset=False), rollout()
    assert "cond[" in jaxpr
    assert np.asarray(every[1]).sum() >= 4  # both copies' envs finished an episode
    for name, a, b in zip(("obs", "done", "reward"), every, lazy):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)
