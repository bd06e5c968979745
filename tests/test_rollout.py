"""The batched-env contract (`mjx_envs.BatchedEnv`: VecEnv and SawyerVecEnv satisfy it) and one
prior rollout (`priors.rollout`) on it."""

import warnings

import jax
import numpy as np
import pytest

import mjx_envs
import priors
import priors.specs
from mjx_envs import BatchedEnv


def test_vec_env_satisfies_the_contract_and_counts_agent_steps():
    v = mjx_envs.make_vec("drawer-close", 2, action_repeat=2, impl="cpu")
    assert isinstance(v, BatchedEnv) and not isinstance(object(), BatchedEnv)
    assert (v.horizon, v.action_repeat, v.episode_steps) == (125, 2, 63)
    assert v.task_id == mjx_envs.task_id("drawer-close") and v.obs_type == "state"
    assert mjx_envs.make_vec("button-press-topdown", 1, impl="cpu").episode_steps == 88  # 175
    assert mjx_envs.make_vec("drawer-close", 1, action_repeat=3, horizon=7,
                             impl="cpu").episode_steps == 3
    assert [mjx_envs.episode_steps(h, r) for h, r in ((125, 2), (125, 1), (6, 3))] == [63, 125, 2]
    s = v.reset(jax.random.key(0))
    assert v.state_obs(s) is s.obs and v.final_state_obs(s) is s.info["final_obs"]
    pix = mjx_envs.make_vec("drawer-close", 2, obs_type="pixels", horizon=4, impl="cpu")
    assert isinstance(pix, BatchedEnv) and pix.episode_steps == 2
    s = pix.reset(jax.random.key(0))
    assert pix.state_obs(s).shape == (2, mjx_envs.OBS_SIZE) and s.obs.shape == (2, 84, 84, 9)
    assert pix.final_state_obs(s) is s.info["final_state_obs"]


def test_sawyer_env_satisfies_the_contract():
    pytest.importorskip("metaworld")
    from mjx_envs.sawyer import make_sawyer_vec

    h = make_sawyer_vec("drawer-close", 2, horizon=125, action_repeat=2)
    assert isinstance(h, BatchedEnv)
    assert (h.episode_steps, h.task_id) == (63, mjx_envs.task_id("drawer-close"))
    mt10 = make_sawyer_vec("reach", 1)  # MT10's tasks have ids
    assert mt10.task_id == mjx_envs.task_id("reach")
    other = make_sawyer_vec("basketball", 1)  # a Meta-World task outside MT10: no task id
    assert not isinstance(other, BatchedEnv)
    with pytest.raises(AttributeError, match="no task id"):
        other.task_id
    h.close(), mt10.close(), other.close()


def test_expert_rollout_succeeds_and_records_every_step():
    v = mjx_envs.make_vec("drawer-close", 2, action_repeat=2, impl="cpu")
    prior = priors.make_policy("expert", "drawer-close")
    r = jax.jit(lambda k: priors.rollout(v, prior, k, record=lambda s, a, s2: (
        s.obs, a, s2.metrics["success"])))(jax.random.key(0))
    obs, acts, succ = r.records
    assert obs.shape == (63, 2, 39) and acts.shape == (63, 2, 4) and succ.shape == (63, 2)
    np.testing.assert_array_equal(r.won, 1.0)
    np.testing.assert_array_equal(r.won, succ.max(0))
    np.testing.assert_array_equal(obs[0], r.first.obs)
    assert np.all(np.asarray(r.ret) > 0)
    short = jax.jit(lambda k: priors.rollout(v, prior, k, steps=3))(jax.random.key(0))
    assert short.records is None and short.won.shape == (2,)


def _p_gain_filters():
    return [f for f in warnings.filters if f[1] is not None and "too high" in f[1].pattern]


def test_importing_sawyer_compare_changes_no_global_state():
    pytest.importorskip("metaworld")
    from experiments import sawyer_compare

    assert "metaworld" not in priors.specs._REGISTERED["policy"] and not _p_gain_filters()
    sawyer_compare.register_priors()
    try:
        assert priors.make_policy("random").name == "random" and _p_gain_filters()
    finally:
        for name in ("metaworld", "random"):
            priors.specs._REGISTERED["policy"].pop(name, None)


def test_sawyer_compare_set_reaches_both_envs_config_and_fails_fast():
    pytest.importorskip("metaworld")
    import argparse

    from experiments import sawyer_compare

    a = argparse.Namespace(num_envs=4, frames=1000, eval_every_frames=500, eval_episodes=2,
                           hidden_dim=32, policy_prior="expert", value_prior="oracle",
                           success_prior="ground_truth", set=["agent.kl_std=0.1"])
    assert sawyer_compare.fac_config("drawer-close", 1, a).agent.kl_std == 0.1
    with pytest.raises(ValueError, match="unknown config field 'agent.no_such'"):
        sawyer_compare.fac_config("drawer-close", 1, argparse.Namespace(
            **vars(a) | {"set": ["agent.no_such=1"]}))
    with pytest.raises(ValueError, match="PATH=VALUE"):
        sawyer_compare.main(["--set", "agent.kl_std", "--out", "/nonexistent/never"])
