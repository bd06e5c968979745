"""DrQ-v2's networks in flax.linen: conv encoder, actor, twin critic (drqv2.py)."""

from __future__ import annotations

import flax.linen as nn
import jax
import jax.numpy as jnp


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
    """4 conv 3x3, 32 channels, first stride 2, on obs/255 - 0.5 (NHWC uint8 in).
    `dtype`: compute dtype of the convolutions (float32 parameters either way); the features
    come out float32."""

    dtype: str = "float32"

    @nn.compact
    def __call__(self, pixels: jax.Array) -> jax.Array:
        x = (pixels.astype(jnp.float32) / 255.0 - 0.5).astype(self.dtype)
        for i in range(4):
            x = nn.relu(nn.Conv(32, (3, 3), strides=2 if i == 0 else 1, padding="VALID",
                                kernel_init=orthogonal(jnp.sqrt(2.0)), dtype=self.dtype,
                                param_dtype=jnp.float32)(x))
        return x.reshape(x.shape[:-3] + (-1,)).astype(jnp.float32)


def _mlp(x, hidden: int, out: int, layernorm: bool):
    init = orthogonal(jnp.sqrt(2.0))
    for _ in range(2):
        x = nn.Dense(hidden, kernel_init=init)(x)
        if layernorm:
            x = nn.LayerNorm()(x)
        x = nn.relu(x)
    return nn.Dense(out, kernel_init=orthogonal(1.0))(x)


class Trunk(nn.Module):
    """Linear -> LayerNorm -> Tanh to feature_dim."""

    feature_dim: int

    @nn.compact
    def __call__(self, h):
        return jnp.tanh(nn.LayerNorm()(nn.Dense(self.feature_dim)(h)))


class Actor(nn.Module):
    action_dim: int
    feature_dim: int
    hidden_dim: int
    layernorm: bool = False

    @nn.compact
    def __call__(self, h):
        """-> tanh mean action."""
        z = Trunk(self.feature_dim)(h)
        return jnp.tanh(_mlp(z, self.hidden_dim, self.action_dim, self.layernorm))


class Critic(nn.Module):
    feature_dim: int
    hidden_dim: int
    layernorm: bool = False

    @nn.compact
    def __call__(self, h, action):
        """-> (Q1, Q2), each [...]."""
        z = jnp.concatenate([Trunk(self.feature_dim)(h), action], axis=-1)
        q1 = _mlp(z, self.hidden_dim, 1, self.layernorm)[..., 0]
        q2 = _mlp(z, self.hidden_dim, 1, self.layernorm)[..., 0]
        return q1, q2


def random_shift(key: jax.Array, images: jax.Array, pad: int = 4) -> jax.Array:
    """DrQ's augmentation: replicate-pad by `pad` and crop back at a random offset per image."""
    n, h, w, _ = images.shape
    padded = jnp.pad(images, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    offsets = jax.random.randint(key, (n, 2), 0, 2 * pad + 1)

    def crop(img, off):
        return jax.lax.dynamic_slice(img, (off[0], off[1], 0), (h, w, img.shape[-1]))

    return jax.vmap(crop)(padded, offsets)
