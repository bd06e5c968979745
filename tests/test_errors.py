import jax
import jax.numpy as jnp
import pytest

import mjx_envs
from tests.conftest import compiled


@pytest.mark.parametrize("kwargs, msg", [
    (dict(task="drawer-opn"), "unknown task"),
    (dict(task="drawer-open", obs="rgb"), "obs must be"),
    (dict(task="drawer-open", impl="cuda"), "impl must be"),
    (dict(task="drawer-open", obs="pixels", impl="jax"), "needs impl='cpu' or 'warp'"),
    (dict(task="drawer-open", frictionless=True), "unsupported option"),
])
def test_make_rejects_bad_input(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        mjx_envs.make(**kwargs)


def test_task_names_accept_v3_suffix():
    assert mjx_envs.canonical_task("drawer-open-v3") == "drawer-open"
    assert set(mjx_envs.TASKS) >= {"drawer-open", "drawer-close"}


def test_make_vec_rejects_bad_sizes():
    with pytest.raises(ValueError, match="num_envs"):
        mjx_envs.make_vec("drawer-open", 0)
    with pytest.raises(ValueError, match="frame_stack"):
        mjx_envs.make_vec("drawer-open", 2, frame_stack=0)


def test_wrong_action_shape_fails_before_compile():
    env, reset, _ = compiled("drawer-open")
    s = reset(jax.random.key(0))
    with pytest.raises(ValueError, match="action must have shape"):
        jax.eval_shape(env.step, s, jnp.zeros(3))
