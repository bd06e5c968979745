"""Replay and success buffers on synthetic data (no env, fast)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from fac_jax import buffers, losses


def _fill(pixels, steps, ends, n_env=2, cap=16, horizon=5):
    """Rows whose obs encode (env, step): state obs[0] = 100*env + step; pixel frames filled
    with step % 250. Episodes end after the steps in `ends`."""
    ex = jnp.zeros((84, 84, 9), jnp.uint8) if pixels else jnp.zeros(39)
    buf = buffers.replay_init(n_env, cap, ex, pixels, horizon)
    t_in_ep = np.zeros(n_env, np.int32)
    for t in range(steps):
        last = jnp.full(n_env, t in ends)
        if pixels:
            obs = jnp.full((n_env, 84, 84, 9), t % 250, jnp.uint8)
            nxt = jnp.full((n_env, 84, 84, 9), (t + 1) % 250 if t not in ends else 251, jnp.uint8)
        else:
            obs = jnp.zeros((n_env, 39)).at[:, 0].set(100 * jnp.arange(n_env) + t)
            nxt = obs.at[:, 0].add(1000 if t in ends else 1)
        buf = buffers.replay_add(buf, obs, jnp.zeros((n_env, 4)), jnp.full(n_env, 1.0),
                                 jnp.zeros((n_env, 4)), last, jnp.asarray(t_in_ep), nxt, pixels)
        t_in_ep = np.where(t in ends, 0, t_in_ep + 1)
    return buf


def test_circular_pointer_and_size():
    buf = _fill(False, 20, ends=set(), cap=16)
    assert int(buf.ptr) == 4 and int(buf.size) == 16
    # row 3 holds step 19 (overwritten in place), row 4 the oldest (step 4)
    assert float(buf.obs[0, 3, 0]) == 19 and float(buf.obs[0, 4, 0]) == 4


def test_nstep_windows_stop_at_episode_end():
    buf = _fill(False, 12, ends={4, 9})
    batch = buffers.replay_sample(buf, jax.random.key(0), 512, 3, 0.5, 3, False)
    step = (np.asarray(batch["obs"][:, 0]) % 100).astype(int)
    ret, disc = np.asarray(batch["return"]), np.asarray(batch["discount"])
    nxt = (np.asarray(batch["next_obs"][:, 0]) % 100).astype(int)
    for s, r, d, n in zip(step, ret, disc, nxt):
        # steps until the end of the window: the episode ends after steps 4 and 9
        m = min(3, min(e - s + 1 for e in (4, 9, 99) if e >= s))
        np.testing.assert_allclose(r, sum(0.5 ** j for j in range(m)))
        np.testing.assert_allclose(d, 0.5 ** m)
        ended = (s + m - 1) in (4, 9)
        # bootstrap: the final obs of the episode (marked +1000), else obs of step s+m
        assert n == ((s + m - 1 + 1000) % 100 if ended else s + m)
    assert int(step.max()) <= 12 - 3 - 1  # the newest rows wait for their windows


def test_pixel_stacks_rebuilt_and_clipped_at_episode_start():
    buf = _fill(True, 12, ends={4})
    batch = buffers.replay_sample(buf, jax.random.key(1), 256, 3, 0.99, 3, True)
    obs = np.asarray(batch["obs"])[:, 0, 0, :]  # [B, 9]: frames of (t-2, t-1, t)
    nxt = np.asarray(batch["next_obs"])[:, 0, 0, :]
    for o, n in zip(obs, nxt):
        t = o[-1]
        start = 0 if t <= 4 else 5
        expect = [max(t - 2, start)] * 3 + [max(t - 1, start)] * 3 + [t] * 3
        np.testing.assert_array_equal(o, expect)
        if t in (2, 3, 4):  # the window meets the end after step 4: steps 3, 4, final (251)
            np.testing.assert_array_equal(n, [3] * 3 + [4] * 3 + [251] * 3)
    assert np.asarray(batch["valid"]).all()


def test_success_buffer_keeps_only_judged_episodes():
    sb = buffers.success_init(3, 2, 4, jnp.zeros(39))
    for t in range(4):
        obs = jnp.zeros((2, 39)).at[:, 0].set(jnp.array([t, 10 + t]))
        last = jnp.full(2, t == 3)
        sb = buffers.success_stage(sb, obs, jnp.ones((2, 4)) * t, jnp.full(2, t), last,
                                   jnp.array([1.0, 0.0]))  # env 0 succeeded, env 1 did not
    assert int(sb.count) == 1 and list(np.asarray(sb.length)) == [4, 0, 0]
    s = buffers.success_sample(sb, jax.random.key(0), 64)
    assert set(np.asarray(s["obs"][:, 0]).astype(int)) <= {0, 1, 2, 3}
    assert np.asarray(s["valid"]).all()
    empty = buffers.success_sample(buffers.success_init(3, 2, 4, jnp.zeros(39)),
                                   jax.random.key(0), 8)
    assert not np.asarray(empty["valid"]).any()


def test_shaped_reward_is_potential_based():
    r = losses.shaped_reward(jnp.array([0.0, 1.0]), jnp.array([-2.0, -1.0]),
                             jnp.array([-1.0, 0.0]), 100.0, 0.99)
    np.testing.assert_allclose(np.asarray(r), [0.99 * -1 + 2, 100 + 0 + 1])
    # a closed loop of states earns (gamma - 1) * sum of potentials: no free reward cycles
    v = jnp.array([-3.0, -1.0, -2.0])
    loop = losses.shaped_reward(0.0, v, jnp.roll(v, -1), 100.0, 1.0).sum()
    assert abs(float(loop)) < 1e-6


def test_success_buffer_restacks_pixel_frames_as_the_env_stacked_them():
    k = 3
    sb = buffers.success_init(2, 1, 5, jnp.zeros((2, 2, 3 * k), jnp.uint8), frame_stack=k)
    assert sb.obs.shape == (2, 5, 2, 2, 3)  # one frame per step is stored
    frames = []
    for t in range(5):
        frames = [t] * k if t == 0 else frames[1:] + [t]  # the env's stack after step t
        obs = jnp.concatenate([jnp.full((1, 2, 2, 3), f, jnp.uint8) for f in frames], -1)
        sb = buffers.success_stage(sb, obs, jnp.full((1, 4), float(t)), jnp.full(1, t),
                                   jnp.array([t == 4]), jnp.ones(1))
    s = buffers.success_sample(sb, jax.random.key(0), 64, frame_stack=k)
    assert s["obs"].shape == (64, 2, 2, 3 * k)
    for o, a in zip(np.asarray(s["obs"]), np.asarray(s["action"])):
        t = int(a[0])
        expect = [max(t - 2, 0)] * 3 + [max(t - 1, 0)] * 3 + [t] * 3
        np.testing.assert_array_equal(o[0, 0], expect)
    assert len({int(a[0]) for a in np.asarray(s["action"])}) > 2


def test_success_buffer_rule_any_step_keeps_an_episode_whose_success_passed():
    """Two episodes of 4 steps per env: env 0 is judged successful only at step 1 (a button
    pressed that springs back), env 1 only at its last step; then a second episode of env 0
    with no success must not inherit the first one's flag."""
    def fill(rule):
        sb = buffers.success_init(4, 2, 4, jnp.zeros(39))
        for ep in range(2):
            for t in range(4):
                judged = jnp.array([float(ep == 0 and t == 1), float(t == 3)])
                sb = buffers.success_stage(sb, jnp.zeros((2, 39)), jnp.zeros((2, 4)),
                                           jnp.full(2, t), jnp.full(2, t == 3), judged, rule)
        return int(sb.count)
    assert fill("any_step") == 3  # env 0's first episode, env 1's two
    assert fill("final_step") == 2  # env 1's two only
    with pytest.raises(ValueError, match="success buffer rule"):
        fill("sometimes")


def _barrier_avals(fn, *args):
    eqns = jax.make_jaxpr(fn)(*args).jaxpr.eqns
    return [(v.aval.dtype, v.aval.shape) for e in eqns if e.primitive.name == "optimization_barrier"
            for v in e.invars]


def test_sampled_indices_are_materialized_before_the_gathers():
    """The random rows pass an optimization barrier: fused into the frame gathers, their
    threefry hashes would run once per gathered byte."""
    buf = _fill(True, 12, ends={4}, cap=16)
    rows = _barrier_avals(lambda b, k: buffers.replay_sample(b, k, 8, 3, 0.9, 3, True), buf,
                          jax.random.key(0))
    assert rows == [(jnp.int32, (8,)), (jnp.int32, (8,))]
    sb = buffers.success_init(4, 2, 5, jnp.zeros((84, 84, 9), jnp.uint8), frame_stack=3)
    rows = _barrier_avals(lambda s, k: buffers.success_sample(s, k, 8, 3), sb, jax.random.key(0))
    assert rows == [(jnp.int32, (8,)), (jnp.int32, (8,))]
