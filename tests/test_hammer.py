"""hammer's own pieces: registration, its Meta-World-like gripper, success, and the expert's
branches (the shared task tests in test_tasks.py / test_env.py cover resets, rewards, obs)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
import priors
from tests.conftest import compiled


def test_registered_with_metaworld_conventions():
    assert "hammer" in mjx_envs.TASKS and mjx_envs.canonical_task("hammer-v3") == "hammer"
    env, _, _ = compiled("hammer")
    assert env.horizon == 125 and env.observation_size == 39
    assert mjx_envs.task_id("hammer-v3") == mjx_envs.PAPER_TASKS.index("hammer")


def test_gripper_is_force_driven_and_slow_like_the_sawyers():
    """Meta-World's Sawyer: effort 0 leaves the fingers open, a grab closes them over several
    steps (the scripted policy relies on both to come down around the handle), effort -1 opens
    them again; an empty grip stops at shut instead of pushing the fingers through each other."""
    env, reset, step = compiled("hammer")
    m = env.mj_model
    fingers = [m.jnt_qposadr[m.joint(j).id] for j in ("finger_left", "finger_right")]
    s = reset(jax.random.key(0))
    for _ in range(5):
        s = step(s, jnp.array([0.0, 0.0, 0.0, 0.0]))
    assert float(s.obs[3]) >= 0.9
    gaps = []
    for _ in range(20):
        s = step(s, jnp.array([0.0, 0.0, 0.0, 0.8]))
        gaps.append(float(s.obs[3]))
        assert np.asarray(s.data.qpos[np.array(fingers)]).min() > -2e-3
    assert gaps[0] > 0.8 and gaps[-1] < 0.15  # not shut in a step; shut within 20
    assert all(b <= a + 1e-3 for a, b in zip(gaps, gaps[1:]))
    for _ in range(15):
        s = step(s, jnp.array([0.0, 0.0, 0.0, -1.0]))
    assert float(s.obs[3]) >= 0.9


def test_success_is_the_nail_driven_past_9cm():
    env, reset, _ = compiled("hammer")
    s = reset(jax.random.key(1))
    for nail, success in ((0.0, 0.0), (0.085, 0.0), (0.095, 1.0)):
        data = s.data.replace(qpos=s.data.qpos.at[env._qadr_nail].set(nail))
        _, metrics = jax.jit(env.evaluate_state)(data, s.obs, jnp.zeros(4), s.info["task"])
        assert float(metrics["success"]) == success, nail


@pytest.mark.parametrize("seed", [0, 1])
def test_expert_matches_metaworld_policy_near_the_hammer(seed):
    """Random states mostly hit the policy's first branch; these sit the hand around the grasp
    point so every branch (approach, drop, level, strike) and both grab efforts are compared."""
    from fac_jax.demo import scripted_policy
    rng = np.random.default_rng(seed)
    n = 400
    state = rng.uniform(-0.5, 1.0, (n, mjx_envs.OBS_SIZE)).astype(np.float32)
    hammer = rng.uniform([-0.1, 0.4, 0.0], [0.2, 0.6, 0.15], (n, 3))
    grip = hammer + np.array([-0.04, 0.0, -0.01])
    hand = grip + rng.normal(0.0, [0.03, 0.03, 0.06], (n, 3))
    near_goal = rng.uniform(size=n) < 0.3  # some at the level / strike stage
    hand[near_goal] = np.array([0.05, 0.6, 0.16]) + rng.normal(0.0, 0.015, (near_goal.sum(), 3))
    hammer[near_goal] = hand[near_goal] - np.array([-0.04, 0.0, -0.01])
    state[:, :3], state[:, 4:7] = hand, hammer
    inp = priors.prior_input(state, "hammer")
    ours, _ = jax.jit(priors.act)(priors.make_policy("expert", "hammer"), inp, (),
                                  jax.random.key(0))
    ref = scripted_policy("hammer")
    theirs = np.stack([np.clip(ref.get_action(x.astype(np.float64)), -1, 1) for x in state])
    assert len(np.unique(theirs[:, 3])) == 2  # both grab efforts occur
    np.testing.assert_allclose(np.asarray(ours), theirs, atol=1e-4)


@pytest.mark.parametrize("obs", ["state", "pixels"])
def test_make_vec_both_obs_types(obs):
    v = mjx_envs.make_vec("hammer-v3", 2, obs_type=obs, horizon=4)
    assert v.horizon == 4 and v.task_env.spec.name == "hammer"
    s = jax.jit(v.reset)(jax.random.key(0))
    s1 = jax.jit(v.step)(s, jnp.tile(jnp.array([[0.0, 1.0, -1.0, 0.8]]), (2, 1)))
    shape = (2, 39) if obs == "state" else (2, 84, 84, 9)
    state = s1.info["state_obs"] if obs == "pixels" else s1.obs
    assert s1.obs.shape == shape and state.shape == (2, 39)
    assert np.isfinite(np.asarray(state)).all()
    r = np.asarray(s1.reward)
    assert np.isfinite(r).all() and (r >= 0).all() and (r <= 10.0).all()
    if obs == "pixels":
        assert s1.obs.dtype == jnp.uint8 and np.asarray(s1.obs).std() > 5
