import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs


@pytest.fixture(scope="module")
def venv():
    v = mjx_envs.make_vec("drawer-close", 2, obs_type="state", action_repeat=2, horizon=4)
    return v, jax.jit(v.reset), jax.jit(v.step)


def test_vec_time_limit_and_auto_reset(venv):
    v, reset, step = venv
    s = reset(jax.random.key(0))
    assert s.obs.shape == (2, 39)
    assert not np.allclose(np.asarray(s.obs[0, 4:7]), np.asarray(s.obs[1, 4:7]))  # per-env draws
    a = jnp.tile(jnp.array([[0.0, -1.0, 0.0, -1.0]]), (2, 1))
    s1 = step(s, a)  # 2 env steps
    assert (np.asarray(s1.done) == 0).all() and (np.asarray(s1.info["steps"]) == 2).all()
    s2 = step(s1, a)  # 4 env steps: horizon reached -> truncated and reset
    assert (np.asarray(s2.done) == 1).all() and (np.asarray(s2.info["truncation"]) == 1).all()
    assert (np.asarray(s2.info["steps"]) == 0).all()
    # the observation is the new episode's first; the old one's last is kept
    np.testing.assert_allclose(np.asarray(s2.obs[:, 18:36]), np.asarray(s2.obs[:, :18]))
    assert not np.allclose(np.asarray(s2.info["final_obs"]), np.asarray(s2.obs))
    np.testing.assert_allclose(np.asarray(s2.info["episode_return"]),
                               np.asarray(s1.reward + s2.reward), rtol=1e-5)


def test_vec_rejects_wrong_batch(venv):
    v, reset, _ = venv
    s = reset(jax.random.key(0))
    with pytest.raises(ValueError, match="actions must have shape"):
        jax.eval_shape(v.step, s, jnp.zeros((3, 4)))


def test_pixel_env_single_world_and_vmap_error():
    env = mjx_envs.make("drawer-open", obs_type="pixels")
    s = jax.jit(env.reset)(jax.random.key(0))
    assert s.obs.shape == (84, 84, 3) and s.obs.dtype == jnp.uint8
    assert s.info["state_obs"].shape == (39,)
    img = np.asarray(s.obs)
    assert img.std() > 5  # a real picture, not a blank buffer
    s2 = jax.jit(env.step)(s, jnp.array([1.0, 0.0, 0.0, 0.0]))
    assert s2.obs.shape == (84, 84, 3)
    with pytest.raises(ValueError, match="renders exactly one world"):
        jax.vmap(env.reset)(jax.random.split(jax.random.key(0), 2))


def test_warp_vec_state_matches_jax_backend():
    """The Warp batch path (shared contact buffers, Data.where resets) simulates what JAX does."""
    a = jnp.tile(jnp.array([[0.5, 0.3, -0.2, 1.0]]), (2, 1))
    hands = {}
    for impl in ("jax", "warp"):
        v = mjx_envs.make_vec("drawer-open", 2, impl=impl, horizon=4)
        s = jax.jit(v.reset)(jax.random.key(3))
        step = jax.jit(v.step)
        s = step(step(s, a), a)  # horizon hit on the 2nd call: envs reset in place
        hands[impl] = (np.asarray(s.info["final_obs"][:, :3]), np.asarray(s.obs))
        assert (np.asarray(s.done) == 1).all()
        if impl == "warp":
            assert s.data._impl.contact__type.ndim == 1  # shared across worlds, not batched
    np.testing.assert_allclose(hands["warp"][0], hands["jax"][0], atol=2e-3)
    np.testing.assert_allclose(hands["warp"][1], hands["jax"][1], atol=2e-3)


def test_vec_pixels_frame_stack():
    v = mjx_envs.make_vec("drawer-open", 2, obs_type="pixels", horizon=4)
    s = jax.jit(v.reset)(jax.random.key(0))
    assert s.obs.shape == (2, 84, 84, 9) and s.obs.dtype == jnp.uint8
    assert s.info["state_obs"].shape == (2, 39)
    first = np.asarray(s.obs)
    np.testing.assert_array_equal(first[..., :3], first[..., 6:])  # reset: 3 copies
    step = jax.jit(v.step)
    s1 = step(s, jnp.tile(jnp.array([[1.0, 0.0, 0.0, 0.0]]), (2, 1)))
    o1 = np.asarray(s1.obs)
    np.testing.assert_array_equal(o1[..., :6], first[..., 3:])  # rolled by one frame
    assert np.abs(o1[..., 6:].astype(int) - first[..., 6:]).sum() > 0  # the hand moved


def test_compiled_pixel_program_outlives_its_env():
    """A compiled program holds its render context by key only; once its env is collected it
    must still render (Warp looks the context up at every call on the CPU and at every
    re-capture on a GPU), and a later env of the same spec reuses the context."""
    import gc

    from mjx_envs.pixels import CONTEXTS

    v = mjx_envs.make_vec("drawer-close", 2, obs_type="pixels", impl="cpu", horizon=4)
    s = jax.jit(v.reset)(jax.random.key(0))
    step = jax.jit(v.step).lower(s, jnp.zeros((2, mjx_envs.ACTION_SIZE))).compile()
    first = step(s, jnp.zeros((2, mjx_envs.ACTION_SIZE)))
    del v
    gc.collect()
    again = step(s, jnp.zeros((2, mjx_envs.ACTION_SIZE)))  # KeyError if the context was freed
    np.testing.assert_array_equal(np.asarray(first.obs), np.asarray(again.obs))
    assert int(np.asarray(again.obs).max()) > 0
    made = CONTEXTS.created
    mjx_envs.make_vec("drawer-close", 2, obs_type="pixels", impl="cpu", horizon=4)
    assert CONTEXTS.created == made  # the freed context was handed on


def test_any_over_copies_reduces_every_enclosing_vmap_and_stays_unbatched():
    from mjx_envs.vec import any_over_copies

    def f(flag, x):  # a cond on the flag: a batched flag would make it a select
        return jax.lax.cond(any_over_copies(flag), lambda: x * 0, lambda: x + 1)

    flags = jnp.zeros((3, 2), bool).at[1, 0].set(True)
    x = jnp.ones((3, 2))
    assert f(jnp.bool_(True), jnp.float32(1.0)) == 0.0  # unbatched: the flag itself
    np.testing.assert_array_equal(jax.vmap(f)(flags[0], x[0]), [2.0, 2.0])  # none set
    np.testing.assert_array_equal(jax.vmap(f)(flags[1], x[1]), [0.0, 0.0])  # one of two
    np.testing.assert_array_equal(jax.vmap(jax.vmap(f))(flags, x), np.zeros((3, 2)))
    assert "cond[" in str(jax.make_jaxpr(jax.vmap(jax.vmap(f)))(flags, x))
