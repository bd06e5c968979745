"""One gradient update on a synthetic pixel batch: the bf16 encoder option."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from fac_jax.agent import HParams, Networks, update
from fac_jax.config import AgentConfig
from fac_jax.networks import random_shift
from mjx_envs.names import ACTION_SIZE

CFG = AgentConfig(hidden_dim=32, feature_dim=8, batch_size=4)


def _batch(key, b=4):
    k1, k2, k3, k4 = jax.random.split(key, 4)
    img = lambda k: jax.random.randint(k, (b, 84, 84, 9), 0, 256).astype(jnp.uint8)  # noqa: E731
    batch = {"obs": img(k1), "next_obs": img(k2), "action": jnp.zeros((b, 4)),
             "prior_action": jnp.zeros((b, 4)), "return": jnp.ones(b),
             "discount": jnp.full(b, 0.99), "valid": jnp.ones(b)}
    succ = {"obs": img(k3), "action": jax.random.uniform(k4, (b, 4), minval=-1, maxval=1),
            "valid": jnp.ones(b)}
    return batch, succ


def test_bfloat16_encoder_keeps_float32_params_and_close_features():
    hp = HParams.from_config(CFG)
    batch, succ = _batch(jax.random.key(1))
    f32 = Networks(CFG, pixels=True, action_dim=ACTION_SIZE)
    b16 = Networks(dataclasses.replace(CFG, encoder_dtype="bfloat16"), pixels=True,
                   action_dim=ACTION_SIZE)
    agent = f32.init(jax.random.key(0), batch["obs"][0], hp)
    h32 = f32.features(agent, batch["obs"])
    h16 = b16.features(agent, batch["obs"])  # same float32 parameters, bf16 convolutions
    assert h16.dtype == jnp.float32
    rel = float(jnp.linalg.norm(h16 - h32) / jnp.linalg.norm(h32))
    assert 0 < rel < 0.05, rel
    for nets in (f32, b16):
        new, m = jax.jit(lambda ag, bt, sc, k: update(nets, ag, hp, bt, sc, k, 0.2, 1.0))(
            agent, batch, succ, jax.random.key(2))
        assert all(np.isfinite(float(v)) for v in m.values())
        for leaf, old in zip(jax.tree.leaves(new.encoder), jax.tree.leaves(agent.encoder)):
            assert leaf.dtype == jnp.float32
            assert not np.array_equal(np.asarray(leaf), np.asarray(old))  # the encoder learns


def test_per_run_encoder_matches_vmap_without_grouped_convolutions():
    from fac_jax.networks import Encoder, per_run

    enc, runs = Encoder(), 3
    x = jax.random.randint(jax.random.key(1), (runs, 2, 84, 84, 9), 0, 256).astype(jnp.uint8)
    params = jax.vmap(lambda k: enc.init(k, x[0]))(jax.random.split(jax.random.key(0), runs))
    f = per_run(enc.apply)
    loss = lambda apply: lambda p, x: (apply(p, x) ** 2).mean()  # noqa: E731
    plain = jax.jit(jax.vmap(jax.value_and_grad(loss(enc.apply))))
    mapped = jax.jit(jax.vmap(jax.value_and_grad(loss(f))))
    for a, b in zip(jax.tree.leaves(plain(params, x)), jax.tree.leaves(mapped(params, x))):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-7)
    hlo = mapped.lower(params, x).as_text()
    assert "convolution" in hlo and f"feature_group_count = {runs}" not in hlo
    assert f"feature_group_count = {runs}" in plain.lower(params, x).as_text()  # what it avoids


def test_the_shifted_pixel_batches_are_materialized_before_the_encoder():
    """The augmented uint8 batches pass an optimization barrier, so XLA cannot fuse the
    replay gather and the shift's indexing into the encoder's float conversion."""
    hp = HParams.from_config(CFG)
    batch, succ = _batch(jax.random.key(1))
    for pixels in (True, False):
        nets = Networks(CFG, pixels=pixels, action_dim=ACTION_SIZE)
        if not pixels:
            batch = {**batch, "obs": jnp.zeros((4, 39)), "next_obs": jnp.zeros((4, 39))}
            succ = {**succ, "obs": jnp.zeros((4, 39))}
        agent = nets.init(jax.random.key(0), batch["obs"][0], hp)
        jaxpr = str(jax.make_jaxpr(lambda ag: update(nets, ag, hp, batch, succ,
                                                     jax.random.key(2), 0.2, 1.0))(agent))
        assert ("optimization_barrier" in jaxpr) == pixels
    # and the shift's offsets, so the crop's gather does not rehash the key per pixel
    eqns = jax.make_jaxpr(random_shift)(jax.random.key(0), _batch(jax.random.key(1))[0]["obs"])
    eqns = eqns.jaxpr.eqns
    assert [(v.aval.dtype, v.aval.shape) for e in eqns if e.primitive.name ==
            "optimization_barrier" for v in e.invars] == [(jnp.int32, (4, 2))]

