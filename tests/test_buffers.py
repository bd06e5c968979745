"""Replay and success buffers on synthetic data (no env, fast)."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from fac_jax import buffers


# ---- n-step windows through replay_add / replay_sample (gamma 0.5, n 3, reward r_t = t) ----
# Every episode end in this codebase is `last` and bootstraps (Meta-World episodes end at the
# time limit; there are no terminal states), so an end is a truncation: discount gamma^m > 0.


def _fill(pixels, steps, ends, cap=16):
    """One env; step t has reward t and observation t (state: obs[0]; pixels: every value of
    its 2x2x3 frame); the final observation of an episode ending after step t is 100 + t,
    unlike the next episode's first observation (t + 1)."""
    ex = jnp.zeros((2, 2, 9), jnp.uint8) if pixels else jnp.zeros(39)
    buf = buffers.replay_init(1, cap, ex, pixels, episode_steps=5)
    t_in_ep, add = 0, jax.jit(buffers.replay_add, static_argnames="pixels")
    for t in range(steps):
        ob = lambda v: (jnp.full((1, 2, 2, 9), v, jnp.uint8) if pixels  # noqa: E731
                        else jnp.zeros((1, 39)).at[0, 0].set(v))
        buf = add(buf, ob(t), jnp.zeros((1, 4)), jnp.full(1, float(t)),
                  jnp.zeros((1, 4)), jnp.array([t in ends]), jnp.array([t_in_ep]),
                  ob(100 + t if t in ends else t + 1), pixels=pixels)
        t_in_ep = 0 if t in ends else t_in_ep + 1
    return buf


@functools.cache
def _windows(pixels):
    """{start step: (return, discount, next obs, obs)} over a large sample."""
    if pixels:  # 14 steps, episodes end after steps 5 and 10
        buf = _fill(True, 14, ends={5, 10})
    else:  # 20 steps into 16 rows (steps 0-3 overwritten), episodes end after 7 and 12
        buf = _fill(False, 20, ends={7, 12})
    sample = jax.jit(buffers.replay_sample, static_argnums=(2, 3, 5, 6))
    b = jax.device_get(sample(buf, jax.random.key(0), 1024, 3, 0.5, 3, pixels))
    assert np.all(b["valid"] == 1)
    if pixels:  # the stacks' frames as numbers: [B, 3]
        obs, nxt = b["obs"][:, 0, 0, ::3], b["next_obs"][:, 0, 0, ::3]
        start = obs[:, -1]
    else:
        obs, nxt = b["obs"][:, 0], b["next_obs"][:, 0]
        start = obs
    out = {}
    for i, s in enumerate(start.astype(int)):
        out.setdefault(s, (b["return"][i], b["discount"][i], nxt[i].tolist(), obs[i].tolist()))
    return out


# by hand: ret = r_s + .5 r_{s+1} + .25 r_{s+2}, cut after an episode's last step
STATE = {  # start: (return, discount, next obs)
    4: (4 + 2.5 + 1.5, 0.125, 7),      # inside episode 0..7
    5: (5 + 3 + 1.75, 0.125, 107),     # ends exactly at the end (m = n): final obs
    6: (6 + 3.5, 0.25, 107),           # m = 2
    7: (7, 0.5, 107),                  # m = 1
    8: (8 + 4.5 + 2.5, 0.125, 11),
    9: (9 + 5 + 2.75, 0.125, 12),
    10: (10 + 5.5 + 3, 0.125, 112),
    11: (11 + 6, 0.25, 112),
    12: (12, 0.5, 112),
    13: (13 + 7 + 3.75, 0.125, 16),
    14: (14 + 7.5 + 4, 0.125, 17),
    15: (15 + 8 + 4.25, 0.125, 18),
    16: (16 + 8.5 + 4.5, 0.125, 19),   # wraps the 16 rows
}


def _check(pixels, table, starts):
    got = _windows(pixels)
    for s in starts:
        ret, disc, nxt = table[s][:3]
        np.testing.assert_allclose(got[s][0], ret, rtol=1e-6, err_msg=f"return from {s}")
        np.testing.assert_allclose(got[s][1], disc, rtol=1e-6, err_msg=f"discount from {s}")
        assert got[s][2] == nxt, (s, got[s][2], nxt)


def test_replay_samples_no_overwritten_row_and_no_window_past_the_newest_row():
    # state: steps 0-3 are overwritten, 19 is the newest (a start of 18 would read row 4 =
    # step 4 as its third step); pixels: 13 is the newest, and a window's next stack needs
    # the row after the window
    assert set(STATE) <= set(_windows(False)) <= set(range(4, 18))
    assert set(PIXELS) <= set(_windows(True)) <= set(range(0, 11))


def test_nstep_window_inside_an_episode_sums_n_rewards_and_bootstraps_gamma_n():
    _check(False, STATE, [4, 8, 9, 13, 14, 15, 16])


def test_nstep_window_stops_at_an_episode_end_and_bootstraps_its_final_obs():
    _check(False, STATE, [6, 7, 11, 12])  # m < n: gamma^m, final obs (not the next reset)


def test_nstep_time_limit_end_is_a_truncation_discount_gamma_m_not_zero():
    _check(False, STATE, [5, 10])  # windows ending on the last step: gamma^3, final obs
    assert all(_windows(False)[s][1] > 0 for s in STATE)


PIXELS = {  # start: (return, discount, next stack, obs stack); episodes 0-5, 6-10, 11-
    2: (2 + 1.5 + 1, 0.125, [3, 4, 5], [0, 1, 2]),
    3: (3 + 2 + 1.25, 0.125, [4, 5, 105], [1, 2, 3]),
    4: (4 + 2.5, 0.25, [4, 5, 105], [2, 3, 4]),
    5: (5, 0.5, [4, 5, 105], [3, 4, 5]),
    6: (6 + 3.5 + 2, 0.125, [7, 8, 9], [6, 6, 6]),  # stack clipped at the episode start
    7: (7 + 4 + 2.25, 0.125, [8, 9, 10], [6, 6, 7]),
    8: (8 + 4.5 + 2.5, 0.125, [9, 10, 110], [6, 7, 8]),
    9: (9 + 5, 0.25, [9, 10, 110], [7, 8, 9]),
    10: (10, 0.5, [9, 10, 110], [8, 9, 10]),
}


def test_pixel_nstep_windows_stacks_and_final_frames_match_hand_numbers():
    _check(True, PIXELS, PIXELS)
    for s, row in PIXELS.items():
        assert _windows(True)[s][3] == row[3], s


def test_circular_pointer_and_size():
    buf = _fill(False, 20, ends=set(), cap=16)
    assert int(buf.ptr) == 4 and int(buf.size) == 16
    # row 3 holds step 19 (overwritten in place), row 4 the oldest (step 4)
    assert float(buf.obs[0, 3, 0]) == 19 and float(buf.obs[0, 4, 0]) == 4


def test_replay_keeps_the_env_success_flag_as_labels_of_next_states():
    ex, add = jnp.zeros(39), jax.jit(buffers.replay_add, static_argnames="pixels")
    buf = buffers.replay_init(2, 8, ex, False, episode_steps=5)
    for t in range(5):  # env 1 succeeds from step 3 on; env 0 never
        nxt = jnp.zeros((2, 39)).at[:, 0].set(t + 1).at[1, 1].set(1.0)
        buf = add(buf, jnp.zeros((2, 39)), jnp.zeros((2, 4)), jnp.zeros(2), jnp.zeros((2, 4)),
                  jnp.zeros(2, bool), jnp.zeros(2, jnp.int32), nxt, pixels=False,
                  env_success=jnp.array([0.0, float(t >= 3)]))
    states, success = buffers.labelled_states(buf)
    assert states.shape == (10, 39)  # only the 5 written rows of each env, env by env
    assert list(states[:, 0]) == [1, 2, 3, 4, 5] * 2 and list(states[:, 1]) == [0] * 5 + [1] * 5
    assert list(success) == [False] * 8 + [True] * 2
    held, flags = buffers.labelled_states(buf, envs=[1])
    assert held.shape == (5, 39) and flags.sum() == 2
    unlabelled = add(buf, jnp.zeros((2, 39)), jnp.zeros((2, 4)), jnp.zeros(2), jnp.zeros((2, 4)),
                     jnp.zeros(2, bool), jnp.zeros(2, jnp.int32), jnp.zeros((2, 39)),
                     pixels=False)
    assert not bool(unlabelled.env_success[:, 5].any())
    pix = buffers.replay_init(1, 8, jnp.zeros((84, 84, 9), jnp.uint8), True, episode_steps=5)
    with pytest.raises(ValueError, match="state replay"):
        buffers.labelled_states(pix)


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
