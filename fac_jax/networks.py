"""DrQ-v2's networks in flax.linen: conv encoder, actor, twin critic (drqv2.py), initialised
as DrQ-v2's `utils.weight_init` (`AgentConfig.init`)."""

from __future__ import annotations

import math
from typing import Callable

import flax.linen as nn
import jax
from jax.custom_batching import custom_vmap
import jax.numpy as jnp

from fac_jax.conv import conv_general_dilated


def orthogonal(scale: float):
    """flax's orthogonal initializer, drawn one matrix at a time under vmap: a batched LAPACK
    QR on the CPU splits its batch over XLA's intra-op thread pool and waits on it, and two of
    them at once deadlocked a 2-core machine (vmapped `init` of a sweep hung for good)."""
    base = nn.initializers.orthogonal(scale)

    def init(key, shape, dtype=jnp.float32):
        @jax.custom_batching.custom_vmap
        def draw(k):
            return base(k, shape, dtype)

        @draw.def_vmap
        def _draw_batched(axis_size, in_batched, k):
            return jax.lax.map(draw, k), True

        return draw(key)

    return init


class Encoder(nn.Module):
    """4 conv 3x3, 32 channels, first stride 2, on obs/255 - 0.5 (NHWC uint8 in); the
    convolutions' gradient is `fac_jax.conv`'s (fast on the CPU inside training's loops;
    `conv=jax.lax.conv_general_dilated` gives autodiff's, for comparison).
    `dtype`: compute dtype of the convolutions (float32 parameters either way); the features
    come out float32."""

    dtype: str = "float32"
    conv: Callable = conv_general_dilated

    @nn.compact
    def __call__(self, pixels: jax.Array) -> jax.Array:
        x = (pixels.astype(jnp.float32) / 255.0 - 0.5).astype(self.dtype)
        for i in range(4):
            x = nn.relu(nn.Conv(32, (3, 3), strides=2 if i == 0 else 1, padding="VALID",
                                kernel_init=orthogonal(jnp.sqrt(2.0)), dtype=self.dtype,
                                param_dtype=jnp.float32,
                                conv_general_dilated=self.conv)(x))
        return x.reshape(x.shape[:-3] + (-1,)).astype(jnp.float32)


def _mlp(x, hidden: int, out: int, layernorm: bool, hidden_gain: float):
    init = orthogonal(hidden_gain)
    for _ in range(2):
        x = nn.Dense(hidden, kernel_init=init)(x)
        if layernorm:
            x = nn.LayerNorm()(x)
        x = nn.relu(x)
    return nn.Dense(out, kernel_init=orthogonal(1.0))(x)


def _gains(init: str):
    """-> (hidden Linears' orthogonal gain, the trunk Linear's initializer) of
    `AgentConfig.init`: DrQ-v2's `weight_init` (gain 1 on every Linear), or "relu_gain"."""
    if init == "drqv2":
        return 1.0, orthogonal(1.0)
    return math.sqrt(2.0), nn.initializers.lecun_normal()


class Trunk(nn.Module):
    """Linear -> LayerNorm -> Tanh to feature_dim."""

    feature_dim: int
    weight_init: str = "drqv2"

    @nn.compact
    def __call__(self, h):
        dense = nn.Dense(self.feature_dim, kernel_init=_gains(self.weight_init)[1])
        return jnp.tanh(nn.LayerNorm()(dense(h)))


class Actor(nn.Module):
    action_dim: int
    feature_dim: int
    hidden_dim: int
    layernorm: bool = False
    weight_init: str = "drqv2"

    @nn.compact
    def __call__(self, h):
        """-> tanh mean action."""
        z = Trunk(self.feature_dim, self.weight_init)(h)
        return jnp.tanh(_mlp(z, self.hidden_dim, self.action_dim, self.layernorm,
                             _gains(self.weight_init)[0]))


class Critic(nn.Module):
    feature_dim: int
    hidden_dim: int
    layernorm: bool = False
    weight_init: str = "drqv2"

    @nn.compact
    def __call__(self, h, action):
        """-> (Q1, Q2), each [...]."""
        z = jnp.concatenate([Trunk(self.feature_dim, self.weight_init)(h), action], axis=-1)
        gain = _gains(self.weight_init)[0]
        q1 = _mlp(z, self.hidden_dim, 1, self.layernorm, gain)[..., 0]
        q2 = _mlp(z, self.hidden_dim, 1, self.layernorm, gain)[..., 0]
        return q1, q2


def per_run(apply):
    """`apply(params, x)` (e.g. the conv encoder's) for vmapping over runs, each with its own
    params: under `jax.vmap` it runs once per run (a loop unrolled at trace time) instead of
    being batched. JAX batches per-run convolution weights into one grouped convolution
    (`feature_group_count` = runs), which is several times slower on GPU and CPU. The
    gradient w.r.t. params writes each run's forward pass again (XLA merges it with the
    forward's: the compiled update has as many convolutions as autodiff's); `x` gets no
    gradient (the encoder's input is data). Unvmapped, it is `apply`."""

    def split(tree, batched, i):
        return jax.tree.map(lambda a, b: a[i] if b else a, tree, batched)

    def stack(outs):
        return jax.tree.map(lambda *a: jnp.stack(a), *outs)

    @custom_vmap
    def forward(params, x):
        return apply(params, x)

    @forward.def_vmap
    def _forward_runs(n, in_batched, params, x):
        return stack([forward(split(params, in_batched[0], i), split(x, in_batched[1], i))
                      for i in range(n)]), True

    @custom_vmap
    def grad_params(params, x, g):
        return jax.vjp(lambda q: apply(q, x), params)[1](g)[0]

    @grad_params.def_vmap
    def _grad_runs(n, in_batched, params, x, g):
        out = stack([grad_params(*(split(a, b, i) for a, b in zip((params, x, g), in_batched)))
                     for i in range(n)])
        return out, jax.tree.map(lambda _: True, out)

    @jax.custom_vjp
    def f(params, x):
        return forward(params, x)

    f.defvjp(lambda params, x: (forward(params, x), (params, x)),
             lambda res, g: (grad_params(*res, g), None))
    return f


def random_shift(key: jax.Array, images: jax.Array, pad: int = 4) -> jax.Array:
    """DrQ's augmentation: replicate-pad by `pad` and crop back at a random offset per image."""
    n, h, w, _ = images.shape
    padded = jnp.pad(images, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    # materialized, so the crop's gather does not rehash the key per pixel
    offsets = jax.lax.optimization_barrier(jax.random.randint(key, (n, 2), 0, 2 * pad + 1))

    def crop(img, off):
        return jax.lax.dynamic_slice(img, (off[0], off[1], 0), (h, w, img.shape[-1]))

    return jax.vmap(crop)(padded, offsets)
