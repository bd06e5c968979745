"""Meta-World's reward building blocks (metaworld/utils/reward_utils.py), in jax.numpy.

Ported from the dm_control-derived helpers Meta-World's v2 rewards are made of, so that each task's
dense reward is the same function of the state as in Meta-World.
"""

from __future__ import annotations

import jax.numpy as jnp

TARGET_RADIUS = 0.05
_VALUE_AT_MARGIN = 0.1


def _sigmoid(x, value_at_1: float, kind: str):
    """Maps distance in margins to (0, 1], 1 at x == 0 (Meta-World's `_sigmoids`)."""
    if kind == "gaussian":
        scale = jnp.sqrt(-2.0 * jnp.log(value_at_1))
        return jnp.exp(-0.5 * (x * scale) ** 2)
    if kind == "long_tail":
        scale = jnp.sqrt(1.0 / value_at_1 - 1.0)
        return 1.0 / ((x * scale) ** 2 + 1.0)
    if kind == "reciprocal":
        scale = 1.0 / value_at_1 - 1.0
        return 1.0 / (jnp.abs(x) * scale + 1.0)
    if kind == "hyperbolic":
        scale = jnp.arccosh(1.0 / value_at_1)
        return 1.0 / jnp.cosh(x * scale)
    if kind == "linear":
        scaled = x * (1.0 - value_at_1)
        return jnp.where(jnp.abs(scaled) < 1.0, 1.0 - scaled, 0.0)
    if kind == "quadratic":
        scaled = x * jnp.sqrt(1.0 - value_at_1)
        return jnp.where(jnp.abs(scaled) < 1.0, 1.0 - scaled**2, 0.0)
    if kind == "tanh_squared":
        scale = jnp.arctanh(jnp.sqrt(1.0 - value_at_1))
        return 1.0 - jnp.tanh(x * scale) ** 2
    raise ValueError(f"unknown sigmoid {kind!r}")


def tolerance(x, bounds=(0.0, 0.0), margin=0.0, sigmoid="gaussian",
              value_at_margin=_VALUE_AT_MARGIN):
    """1 inside `bounds`, decaying with distance/margin outside (Meta-World `tolerance`).

    `margin` may be a traced array (Meta-World computes margins from the reset state); a margin of
    exactly 0 gives the hard 0/1 indicator, as in Meta-World.
    """
    lower, upper = bounds
    in_bounds = (lower <= x) & (x <= upper)
    margin = jnp.asarray(margin, dtype=jnp.float32)
    safe_margin = jnp.where(margin > 0, margin, 1.0)
    d = jnp.where(x < lower, lower - x, x - upper) / safe_margin
    soft = jnp.where(in_bounds, 1.0, _sigmoid(d, value_at_margin, sigmoid))
    hard = jnp.where(in_bounds, 1.0, 0.0)
    return jnp.where(margin > 0, soft, hard)


def hamacher_product(a, b):
    """Hamacher t-norm ab / (a + b - ab), 0 when both are 0 (Meta-World `hamacher_product`)."""
    denom = a + b - a * b
    return jnp.where(denom > 0, a * b / jnp.where(denom > 0, denom, 1.0), 0.0)
