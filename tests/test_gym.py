"""mjx_envs.gym: the Gymnasium API (spaces, autoreset modes, seeds, registration, rendering).

Envs are small (2 envs, MuJoCo's C engine, 3-step episodes) and shared per module: each
instance compiles its own reset and step."""

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.wrappers.vector import RecordEpisodeStatistics

import mjx_envs
import mjx_envs.gym as mg

H = 3  # steps per episode
N = 2  # envs
TASK = "drawer-open"
ACTIONS = np.random.default_rng(0).uniform(-1, 1, (4 * H, N, 4)).astype(np.float32)


@pytest.fixture(scope="module")
def next_env():
    """Next-step autoreset (the default), made through gymnasium's registry."""
    env = gymnasium.make_vec(mg.env_id(TASK), num_envs=N, impl="cpu", horizon=H,
                             render_mode="rgb_array")
    yield env
    env.close()


@pytest.fixture(scope="module")
def same_env():
    env = mg.make_vec(TASK, N, impl="cpu", horizon=H, autoreset_mode="SameStep")
    yield env
    env.close()


@pytest.fixture(scope="module")
def reference():
    """(env, reset obs, [obs, reward, info, frames] per step) of episodes that never end."""
    env = mg.make_vec(TASK, N, impl="cpu", horizon=100, render_mode="rgb_array")
    obs0, _ = env.reset(seed=7)
    steps = []
    for a in ACTIONS[:H]:
        obs, reward, term, trunc, info = env.step(a)
        assert not (term.any() or trunc.any())
        steps.append((obs, reward, info, env.render()))
    yield env, obs0, steps
    env.close()


def test_check_env_on_the_single_env():
    env = gymnasium.make(mg.env_id(TASK), impl="cpu", horizon=20, render_mode="rgb_array")
    check_env(env.unwrapped)  # also makes one env per render mode through the spec
    obs, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == (39,) and isinstance(reward, float) and terminated is False
    assert set(info) == set(mg.INFO_KEYS) and info["success"] in (0.0, 1.0)
    frame = env.render()
    assert frame.shape == (240, 240, 3) and frame.dtype == np.uint8
    env.close()


def test_spaces_dtypes_and_registration(next_env):
    assert isinstance(next_env, VectorEnv) and next_env.spec.id == "fac_jax/drawer-open-v0"
    assert next_env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert next_env.single_observation_space == gymnasium.spaces.Box(-np.inf, np.inf, (39,),
                                                                     np.float32)
    assert next_env.single_action_space == gymnasium.spaces.Box(-1, 1, (4,), np.float32)
    assert next_env.observation_space.shape == (N, 39)
    assert next_env.action_space.shape == (N, 4) and next_env.action_space.dtype == np.float32
    obs, info = next_env.reset(seed=0)
    assert obs in next_env.observation_space and obs.dtype == np.float32
    assert set(info) == set(mg.INFO_KEYS) | {f"_{k}" for k in mg.INFO_KEYS}
    obs, reward, term, trunc, info = next_env.step(next_env.action_space.sample())
    assert obs.shape == (N, 39) and reward.dtype == np.float64 and reward.shape == (N,)
    assert term.dtype == trunc.dtype == np.bool_ and term.shape == trunc.shape == (N,)
    assert info["success"].dtype == np.float64 and info["_success"].all()
    assert all(mg.env_id(t) in gymnasium.registry for t in mjx_envs.TASKS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # re-registering would warn "Overriding environment"
        mg.register_envs()


def test_next_step_autoreset(next_env, reference):
    _, ref_obs0, ref = reference
    obs, _ = next_env.reset(seed=7)
    np.testing.assert_array_equal(obs, ref_obs0)
    for t in range(H):  # the episode as an episode that never ends, truncated at its last step
        obs, reward, term, trunc, info = next_env.step(ACTIONS[t])
        np.testing.assert_allclose(obs, ref[t][0], atol=1e-6)
        np.testing.assert_allclose(reward, ref[t][1], rtol=1e-6)
        assert not term.any() and trunc.tolist() == [t == H - 1] * N
        assert "final_obs" not in info
    np.testing.assert_array_equal(next_env.render(), ref[H - 1][3])  # the last frame shows
    last_frames = next_env.render()
    obs, reward, term, trunc, info = next_env.step(ACTIONS[H])  # the reset step
    assert (reward == 0).all() and not term.any() and not trunc.any()
    assert not np.allclose(obs[:, 4:7], ref_obs0[:, 4:7])  # a new draw of the drawer
    np.testing.assert_array_equal(obs[:, :18], obs[:, 18:36])  # a first observation
    assert all((info[k] == 0).all() for k in mg.INFO_KEYS if k != "success")
    assert not np.array_equal(next_env.render(), last_frames)
    first = obs
    next_env.reset(seed=7)  # again, with another action on the reset step: it is ignored
    for t in range(H):
        next_env.step(ACTIONS[t])
    obs, *_ = next_env.step(-ACTIONS[H])
    np.testing.assert_array_equal(obs, first)
    obs, reward, _, trunc, _ = next_env.step(ACTIONS[H + 1])
    assert not trunc.any() and (reward != 0).all() and not np.allclose(obs, first)


def test_same_step_autoreset(same_env, next_env, reference):
    _, _, ref = reference
    same_env.reset(seed=7)
    next_env.reset(seed=7)
    for t in range(H):
        obs, reward, term, trunc, info = same_env.step(ACTIONS[t])
        next_env.step(ACTIONS[t])
        assert not term.any() and trunc.tolist() == [t == H - 1] * N
        assert ("final_obs" in info) == (t == H - 1)
    assert info["_final_obs"].all() and info["_final_info"].all()
    for i in range(N):
        np.testing.assert_allclose(info["final_obs"][i], ref[H - 1][0][i], atol=1e-6)
    for k in mg.INFO_KEYS:
        np.testing.assert_allclose(info["final_info"][k], ref[H - 1][2][k], atol=1e-6)
        assert info["final_info"][f"_{k}"].all()
    np.testing.assert_allclose(reward, ref[H - 1][1], rtol=1e-6)
    # the new episode's first observation and info: what next-step mode's reset step returns
    first, _, _, _, reset_info = next_env.step(ACTIONS[H])
    np.testing.assert_array_equal(obs, first)
    for k in mg.INFO_KEYS:
        np.testing.assert_array_equal(info[k], reset_info[k])
    a, b = same_env.step(ACTIONS[H]), next_env.step(ACTIONS[H])  # same episodes from here on
    for x, y in zip(a[:4], b[:4]):
        np.testing.assert_array_equal(x, y)


def test_info_layout_matches_gymnasium_sync_vector_env():
    """final_infos / batched_info build what SyncVectorEnv._add_info builds, mixed masks too."""

    class Sync(VectorEnv):
        num_envs = 3

    ended = np.array([True, False, True])
    final_obs = np.arange(3 * 39, dtype=np.float32).reshape(3, 39)
    final_info = {"success": np.array([1.0, 0.0, 0.0]), "near_object": np.array([.5, .2, .1])}
    ours = mg.batched_info(final_info) | mg.final_infos(ended, final_obs, final_info)
    theirs = {}
    for i in range(3):
        if ended[i]:
            one = {"final_obs": final_obs[i], "final_info": {k: float(v[i])
                                                              for k, v in final_info.items()}}
            theirs = Sync()._add_info(theirs, one, i)
        theirs = Sync()._add_info(theirs, {k: float(v[i]) for k, v in final_info.items()}, i)
    assert gymnasium.utils.env_checker.data_equivalence(ours, theirs, exact=True)


def test_seeds(same_env, next_env):
    a, _ = same_env.reset(seed=3)
    b, _ = next_env.reset(seed=3)  # another instance, the same seed: the same episodes
    np.testing.assert_array_equal(a, b)
    c, _ = same_env.reset(seed=4)
    d, _ = same_env.reset()  # the seeded generator goes on
    assert not np.allclose(a, c) and not np.allclose(c, d)
    np.testing.assert_array_equal(same_env.reset(seed=3)[0], a)
    assert not np.allclose(a[0], a[1])  # each env its own draw


@pytest.mark.parametrize("mode", ["same", "next"])
def test_sb3_style_rollout(mode, same_env, next_env):
    """Collect 2 episodes into buffers; returns and ends agree with Gymnasium's own stats."""
    env = RecordEpisodeStatistics(same_env if mode == "same" else next_env)
    steps = 2 * H if mode == "same" else 2 * H + 1  # next-step: one reset step between
    obs_buf = np.zeros((steps, N, 39), np.float32)
    next_obs_buf, act_buf = np.zeros_like(obs_buf), np.zeros((steps, N, 4), np.float32)
    rew_buf, done_buf = np.zeros((steps, N)), np.zeros((steps, N), bool)
    valid = np.ones((steps, N), bool)  # next-step: the reset step is no transition
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    returns, prev_done = [], np.zeros(N, bool)
    for t in range(steps):
        actions = env.action_space.sample()
        next_obs, reward, term, trunc, info = env.step(actions)
        done = term | trunc
        real_next = next_obs.copy()
        if "final_obs" in info:  # same-step: bootstrap from the true last observation
            real_next[info["_final_obs"]] = np.stack(info["final_obs"][info["_final_obs"]])
        obs_buf[t], next_obs_buf[t], act_buf[t] = obs, real_next, actions
        rew_buf[t], done_buf[t], valid[t] = reward, done, ~prev_done
        if "episode" in info:
            returns.append(info["episode"]["r"][info["_episode"]])
        obs, prev_done = next_obs, (done if mode == "next" else np.zeros(N, bool))
    ends = [t for t in range(steps) if done_buf[t].any()]
    assert ends == [H - 1, 2 * H - 1 + (mode == "next")] and done_buf[ends].all()
    episode_returns = [rew_buf[s:e + 1][valid[s:e + 1]].reshape(-1, N).sum(0)
                       for s, e in zip([0, ends[0] + 1], ends)]
    np.testing.assert_allclose(np.stack(returns), np.stack(episode_returns), rtol=1e-6)
    # within an episode, the next observation is the following step's observation
    inside = [t for t in range(steps - 1) if not done_buf[t].any() and valid[t + 1].all()]
    np.testing.assert_array_equal(next_obs_buf[inside], obs_buf[np.array(inside) + 1])
    first_of_next = ends[0] + 1 + (mode == "next")
    assert not np.allclose(next_obs_buf[ends[0]], obs_buf[first_of_next])


def test_render(next_env, same_env):
    next_env.reset(seed=0)
    frames = next_env.render()
    assert isinstance(frames, tuple) and len(frames) == N
    assert all(f.shape == (240, 240, 3) and f.dtype == np.uint8 for f in frames)
    assert frames[0].std() > 5  # a picture, not a blank buffer
    same_env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode='rgb_array'"):
        assert same_env.render() is None


def test_pixels_same_step():
    env = mg.make_vec(TASK, N, impl="cpu", obs_type="pixels", frame_stack=2, horizon=2,
                      autoreset_mode=AutoresetMode.SAME_STEP)
    assert env.single_observation_space == gymnasium.spaces.Box(0, 255, (84, 84, 6), np.uint8)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (N, 84, 84, 6) and obs.dtype == np.uint8 and obs in env.observation_space
    env.step(ACTIONS[0])
    obs, _, _, trunc, info = env.step(ACTIONS[1])
    assert trunc.all() and info["final_obs"][0].shape == (84, 84, 6)
    np.testing.assert_array_equal(obs[..., :3], obs[..., 3:])  # the new episode's first frames
    assert not np.array_equal(info["final_obs"][0], obs[0])
    env.close()


def test_clear_errors(next_env):
    bad = [(dict(task="drawer-opne"), "unknown task"), (dict(num_envs=0), "num_envs"),
           (dict(autoreset_mode="Disabled"), "autoreset_mode"),
           (dict(render_mode="human"), "render_mode"),
           (dict(impl="jax", render_mode="rgb_array"), "impl='cpu' or 'warp'"),
           (dict(num_runs=2), "num_runs"), (dict(horizon=5, max_episode_steps=5), "not both"),
           (dict(obs_type="rgb"), "obs_type must be")]
    for kwargs, match in bad:
        with pytest.raises(ValueError, match=match):
            mg.make_vec(**({"task": TASK, "num_envs": N} | kwargs))
    with pytest.raises(ResetNeeded):
        mg.make_vec(TASK, N, impl="cpu").step(np.zeros((N, 4)))  # nothing compiled yet
    next_env.reset(seed=0)
    for actions, match in [(np.zeros((3, 4)), r"shape \(2, 4\)"), (np.zeros(4), "shape"),
                           (np.full((2, 4), "a"), "numbers"),
                           (np.array([[0, 0, np.nan, 0]] * 2), r"finite.*env\(s\) \[0, 1\]")]:
        with pytest.raises(ValueError, match=match):
            next_env.step(actions)
    for kwargs, match in [(dict(seed=-1), "seed"), (dict(seed=[1, 2]), "seed"),
                          (dict(options={"reset_mask": np.ones(2, bool)}), "no options")]:
        with pytest.raises(ValueError, match=match):
            next_env.reset(**kwargs)
    with pytest.raises(ValueError, match="no autoreset_mode"):
        mg.TaskEnv(TASK, autoreset_mode="SameStep")
