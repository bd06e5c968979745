"""The Meta-World tasks beyond the two drawers: resets, success, rewards, obs."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
from fac_jax.demo import scripted_policy
from tests.conftest import compiled

# every ported task but the two drawer tasks
PORTED_TASKS = [t for t in ("button-press-topdown", "window-close", "door-open", "door-unlock",
                         "hammer", "bin-picking", "window-open", "reach", "peg-insert-side", "push")
             if t in mjx_envs.TASKS]
# Meta-World's v2 rewards are at most 10 for these tasks.
REWARD_MAX = 10.0


@pytest.fixture(params=PORTED_TASKS)
def new_task(request):
    return request.param


def test_registry_gives_every_task_what_the_rest_needs():
    """One line per task: unique ids without gaps (the paper's eight first), its env class,
    Meta-World's policy and its JAX port, a horizon; the lists derive from it."""
    from metaworld import policies

    from mjx_envs.base import FrankaTaskEnv
    from mjx_envs.registry import env_class
    from priors.experts import EXPERTS, expert_for
    from priors.weak import PAPER_PRIOR_RATES

    entries = mjx_envs.REGISTRY
    assert mjx_envs.TASKS == tuple(t.name for t in entries)
    assert len(set(mjx_envs.TASKS)) == len(entries)
    assert sorted(t.id for t in entries) == list(range(len(entries)))
    assert mjx_envs.TASK_IDS[:8] == mjx_envs.PAPER_TASKS
    assert set(mjx_envs.MT10) <= set(mjx_envs.TASKS) and set(PAPER_PRIOR_RATES) == set(
        mjx_envs.PAPER_TASKS)
    assert set(EXPERTS) == {t.policy for t in entries}  # each task's port, and no stray one
    for t in entries:
        assert mjx_envs.task_id(t.name + "-v3") == t.id == mjx_envs.TASK_IDS.index(t.name)
        cls = env_class(t)
        assert issubclass(cls, FrankaTaskEnv) and cls.spec.name == t.name
        assert hasattr(policies, t.policy) and expert_for(t.name) is EXPERTS[t.policy]
        assert t.horizon > 0 and mjx_envs.task_entry(t.name) is t
    with pytest.raises(ValueError, match="unknown task"):
        mjx_envs.task_entry("stick-pull")


def _obj_obs_at_reset(task: str, init: np.ndarray) -> np.ndarray:
    """Where Meta-World's obs[4:7] is at reset, from the sampled object position."""
    if task == "button-press-topdown":  # button body origin (box origin) + 19.3 cm
        return init + np.array([0.0, 0.0, 0.193])
    if task == "window-close":  # handle site of the sash slid 0.2 open
        return init + np.array([0.21, -0.095, 0.0])
    if task in ("reach", "push"):  # the puck's centre, resting on the table
        return init
    if task == "window-open":  # handleOpenStart site of the shut sash
        return init + np.array([-0.04, -0.095, 0.0])
    if task == "door-open":  # Meta-World's handle geom frame on the closed door
        return init + np.array([-0.185 + 0.3757, -0.1 - 0.1071, 0.0])
    if task == "door-unlock":  # lockStartUnlock site of the lock bar turned down (locked)
        return init + np.array([0.0 - 0.01, -0.118 - 0.04, 0.061 - 0.09])
    if task == "bin-picking":  # the cube's centre, resting on the start bin's floor
        return init
    if task == "hammer":  # the hammer body's origin, resting on the table (Meta-World's z 0.028)
        return init + np.array([0.0, 0.0, 0.0284])
    if task == "peg-insert-side":  # pegGrasp of the peg put at the draw (before it settles)
        return init + np.array([0.03, 0.0, 0.01])
    raise KeyError(task)


def test_reset_ranges_respected(new_task):
    env, reset, _ = compiled(new_task)
    keys = jax.random.split(jax.random.key(11), 400)
    tasks = jax.vmap(env.sample_task)(keys)
    pos = np.asarray(tasks.get("rand_vec", tasks["obj_init_pos"]))  # the raw uniform draw
    low, high = np.array(env.spec.obj_low), np.array(env.spec.obj_high)
    assert (pos >= low - 1e-6).all() and (pos <= high + 1e-6).all()
    for i in np.flatnonzero(high - low > 0):  # every randomised axis spans its range
        assert pos[:, i].min() < low[i] + 0.1 * (high - low)[i]
        assert pos[:, i].max() > high[i] - 0.1 * (high - low)[i]
    # the simulated objects are where the draw put them
    for k in keys[:3]:
        s = reset(k)
        init = np.asarray(s.info["task"]["obj_init_pos"])
        np.testing.assert_allclose(np.asarray(s.obs[4:7]), _obj_obs_at_reset(new_task, init),
                                   atol=2e-3)
        np.testing.assert_allclose(np.asarray(s.obs[36:39]),
                                   np.asarray(s.info["task"]["target_pos"]), atol=1e-6)


def test_state_obs_shape(new_task):
    env, reset, step = compiled(new_task)
    s = reset(jax.random.key(0))
    assert s.obs.shape == (39,) and s.obs.dtype == jnp.float32
    s = step(s, jnp.array([0.0, 1.0, 0.0, -1.0]))
    assert s.obs.shape == (39,) and np.isfinite(np.asarray(s.obs)).all()


def test_no_success_when_idling(new_task):
    _, reset, step = compiled(new_task)
    for key in (0, 1):
        s = reset(jax.random.key(key))
        assert float(s.metrics["success"]) == 0.0
        for _ in range(15):
            s = step(s, jnp.array([0.0, 0.0, 0.0, -1.0]))
            assert float(s.metrics["success"]) == 0.0
            assert 0.0 <= float(s.reward) <= REWARD_MAX


def test_scripted_policy_succeeds_with_valid_rewards(new_task):
    env, reset, step = compiled(new_task)
    policy = scripted_policy(new_task)
    for key in (5, 6):
        s = reset(jax.random.key(key))
        rewards, success = [], False
        for _ in range(env.horizon):
            a = policy.get_action(np.asarray(s.obs, np.float64))
            s = step(s, jnp.asarray(a, jnp.float32))
            rewards.append(float(s.reward))
            assert float(s.metrics["diverged"]) == 0.0
            if float(s.metrics["success"]) > 0:
                success = True
                break
        assert success, f"{new_task}: scripted policy failed on key {key}"
        r = np.array(rewards)
        assert np.isfinite(r).all() and (r >= 0).all() and (r <= REWARD_MAX + 1e-4).all()
        assert r[-1] > r[0]  # the dense reward grows as the task gets done


def test_pixels_obs(new_task):
    env = mjx_envs.make(new_task, obs_type="pixels")
    s = jax.jit(env.reset)(jax.random.key(0))
    assert s.obs.shape == (84, 84, 3) and s.obs.dtype == jnp.uint8
    assert s.info["state_obs"].shape == (39,)
    assert np.asarray(s.obs).std() > 5


def test_a_hard_press_holds_the_button_on_its_housing():
    """As in Meta-World, a pressed button's cap rests on the housing (obj_to_target ~1 cm, so
    success holds while the hand keeps pushing), and fingers pushed through the thin cap rest
    on the rod: the button neither passes its housing nor springs back past the hand."""
    import jax.numpy as jnp

    import priors

    env = mjx_envs.make("button-press-topdown", impl="cpu")
    adr = env.qpos_adr("btnbox_joint")
    prior = priors.make_policy("expert", "button-press-topdown")
    tid = mjx_envs.task_id("button-press-topdown")
    step = jax.jit(env.step)
    s = jax.jit(env.reset)(jax.random.key(0))
    for t in range(60):  # the expert brings the hand over the button
        a, _ = priors.act(prior, priors.prior_input(s.obs[None], tid), (), jax.random.key(t))
        s = step(s, a[0])
    qs, succ = [], []
    for _ in range(80):  # then straight down, full force
        s = step(s, jnp.array([0.0, 0.0, -1.0, 1.0]))
        qs.append(float(s.data.qpos[adr]))
        succ.append(float(s.metrics["success"]))
    assert min(qs) > -0.11 and -0.095 < qs[-1] < -0.07, (min(qs), qs[-1])
    assert succ[-1] == 1.0 and sum(succ[-40:]) == 40
