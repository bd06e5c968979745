"""Vmapped pixel runs: one render context for all runs' envs, the same results as each run
alone."""

import jax
import numpy as np
import pytest

from fac_jax import TrainConfig, make_train
from fac_jax.config import AgentConfig

TINY = TrainConfig(task="drawer-close", obs="pixels", num_envs=2, eval_episodes=2, frames=64,
                   seed_frames=8, replay_size=200, eval_every_frames=32,
                   success_buffer_episodes=4,
                   agent=AgentConfig(hidden_dim=32, batch_size=8, feature_dim=8))


@pytest.mark.slow
def test_two_vmapped_pixel_runs_equal_each_run_alone():
    keys = jax.random.split(jax.random.key(0), 2)
    init2, run2, eval2 = make_train(TINY, num_runs=2)
    init1, run1, eval1 = make_train(TINY, num_runs=1)
    both = jax.jit(jax.vmap(init2))(keys)
    reset_images = np.asarray(both.env_state.obs)
    both, m2 = jax.jit(jax.vmap(lambda t: run2(t, 16)))(both)  # past the seed frames: updates
    e2 = jax.jit(jax.vmap(eval2))(both, keys)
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


def test_a_pixel_renderer_made_for_two_runs_refuses_another_count():
    import mjx_envs

    v = mjx_envs.make_vec("drawer-close", 2, obs="pixels", num_runs=2, lazy_reset=False)
    with pytest.raises(ValueError, match="num_runs=3"):
        jax.eval_shape(jax.vmap(v.reset), jax.random.split(jax.random.key(0), 3))
