"""fac_jax.networks: DrQ-v2's initialisation (utils.weight_init) and the shift augmentation."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from fac_jax.agent import HParams, Networks
from fac_jax.config import AgentConfig
from mjx_envs.names import ACTION_SIZE


def _gain(w):
    """The orthogonal gain of a kernel [.., fan_in, fan_out] (flattened to 2-D): the singular
    values of an orthogonal draw times gain are all `gain`."""
    s = np.linalg.svd(np.asarray(w).reshape(-1, w.shape[-1]), compute_uv=False)
    return s.min(), s.max()


@pytest.mark.parametrize("init,hidden,trunk_orthogonal", [("drqv2", 1.0, True),
                                                         ("relu_gain", 2 ** 0.5, False)])
def test_initialisation_is_drqv2s_weight_init(init, hidden, trunk_orthogonal):
    cfg = AgentConfig(hidden_dim=64, feature_dim=16, init=init)
    nets = Networks(cfg, pixels=True, action_dim=ACTION_SIZE)
    agent = nets.init(jax.random.key(0), jnp.zeros((84, 84, 9), jnp.uint8),
                      HParams.from_config(cfg))
    for i in range(4):  # convs: orthogonal, the ReLU gain, zero biases (both settings)
        conv = agent.encoder["params"][f"Conv_{i}"]
        lo, hi = _gain(conv["kernel"])
        assert np.isclose(lo, 2 ** 0.5, rtol=1e-4) and np.isclose(hi, 2 ** 0.5, rtol=1e-4)
        assert not np.asarray(conv["bias"]).any()
    for tree in (agent.actor["params"], agent.critic["params"]):
        for name, layer in jax.tree_util.tree_leaves_with_path(tree):
            path = jax.tree_util.keystr(name)
            if not path.endswith("['kernel']"):
                continue
            lo, hi = _gain(layer)
            if "Trunk" in path:
                assert np.isclose(lo, hi, rtol=1e-4) == trunk_orthogonal, path
            elif layer.shape[-1] in (1, 4):  # the output layers (Q, action): gain 1 in both
                assert np.isclose(lo, 1.0, rtol=1e-4) and np.isclose(hi, 1.0, rtol=1e-4), path
            else:
                assert np.isclose(lo, hidden, rtol=1e-4) and np.isclose(hi, hidden, rtol=1e-4), path


def test_unknown_initialisation_is_refused():
    from fac_jax import config as C

    with pytest.raises(ValueError, match="agent.init"):
        C.validate(C.TrainConfig(agent=AgentConfig(init="xavier")))


def test_orthogonal_init_under_vmap_matches_one_at_a_time():
    import jax

    from fac_jax.networks import orthogonal

    f = orthogonal(1.0)
    keys = jax.random.split(jax.random.key(0), 3)
    batched = np.asarray(jax.jit(jax.vmap(lambda k: f(k, (8, 5))))(keys))
    one = np.stack([np.asarray(f(k, (8, 5))) for k in keys])
    np.testing.assert_allclose(batched, one, atol=1e-6)
    np.testing.assert_allclose(batched[0].T @ batched[0], np.eye(5), atol=1e-5)
