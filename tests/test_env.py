import jax
import jax.numpy as jnp
import numpy as np

from fac_jax.demo import scripted_success_rate
from tests.conftest import compiled


def test_state_obs_shapes_and_layout(task):
    env, reset, step = compiled(task)
    s = reset(jax.random.key(0))
    assert s.obs.shape == (39,) and s.obs.dtype == jnp.float32
    obs = np.asarray(s.obs)
    np.testing.assert_allclose(obs[:3], env.spec.hand_init, atol=5e-3)  # hand at its start
    np.testing.assert_allclose(obs[18:36], obs[:18])  # previous == current at reset
    np.testing.assert_allclose(obs[36:], np.asarray(s.info["task"]["target_pos"]))
    assert 0.9 <= obs[3] <= 1.0  # gripper open
    s2 = step(s, jnp.array([1.0, 0.0, 0.0, -1.0]))
    np.testing.assert_allclose(np.asarray(s2.obs[18:36]), obs[:18])  # shifted history
    assert s2.obs[0] > obs[0]  # hand moved along +x
    assert set(s2.metrics) >= {"success", "diverged", "obj_to_target"}
    assert np.isfinite(float(s2.reward)) and 0.0 <= float(s2.reward) <= 10.0


def test_reset_ranges_respected(task):
    env, _, _ = compiled(task)
    tasks = jax.vmap(env.sample_task)(jax.random.split(jax.random.key(3), 500))
    pos = np.asarray(tasks.get("drawer_pos", tasks.get("rand_vec", tasks.get("obj_init_pos"))))
    low, high = np.array(env.spec.obj_low), np.array(env.spec.obj_high)
    assert (pos >= low - 1e-6).all() and (pos <= high + 1e-6).all()
    i = int(np.argmax(high - low))  # actually randomised over the widest range
    assert pos[:, i].std() > 0.2 * (high - low)[i]


def test_same_key_same_trajectory(task):
    _, reset, step = compiled(task)
    def roll(key):
        s = reset(key)
        for a in jax.random.uniform(jax.random.key(7), (5, 4), minval=-1, maxval=1):
            s = step(s, a)
        return np.asarray(s.obs)
    np.testing.assert_array_equal(roll(jax.random.key(1)), roll(jax.random.key(1)))
    assert not np.array_equal(roll(jax.random.key(1)), roll(jax.random.key(2)))


def test_no_success_without_acting(task):
    _, reset, step = compiled(task)
    s = reset(jax.random.key(0))
    for _ in range(10):
        s = step(s, jnp.zeros(4))
        assert float(s.metrics["success"]) == 0.0


def test_metaworld_scripted_policy_succeeds(task):
    # Meta-World's own Sawyer policy fed our observations (the >= 90% claim is measured over
    # 50 resets by `python -m experiments.scripted_rates`; 8 here keep CI fast).
    assert scripted_success_rate(task, episodes=8)["rate"] >= 7 / 8


def test_divergence_guard_keeps_nan_out():
    env, reset, step = compiled("drawer-open")
    s = reset(jax.random.key(0))
    bad = s.replace(data=s.data.replace(qvel=s.data.qvel.at[0].set(jnp.nan)))
    s2 = step(bad, jnp.zeros(4))
    assert float(s2.metrics["diverged"]) == 1.0 and float(s2.done) == 1.0
    assert np.isfinite(np.asarray(s2.obs)).all() and float(s2.reward) == 0.0
    ok = step(s, jnp.zeros(4))
    assert float(ok.metrics["diverged"]) == 0.0 and float(ok.done) == 0.0
