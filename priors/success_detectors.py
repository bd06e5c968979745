"""Success-reward priors M_R(s) in {0, 1}."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from priors.base import SuccessPrior


def ground_truth() -> SuccessPrior:
    """The simulator's success flag: the paper's default in simulation."""
    return SuccessPrior(params=(), success_fn=lambda params, inp, key: inp.env_success,
                        name="ground_truth")


def noisy(false_positive: float, false_negative: float) -> SuccessPrior:
    """Ground truth flipped independently per call: a failure reads as success with probability
    `false_positive`, a success as failure with `false_negative` (paper: 1.7% / 9.9%). The
    rates are parameters (arrays), so a sweep can vmap over them."""
    for name, r in (("false_positive", false_positive), ("false_negative", false_negative)):
        if not 0.0 <= float(r) <= 1.0:
            raise ValueError(f"{name} rate must be in [0, 1], got {r}")

    def success_fn(params, inp, key):
        fp, fn = params
        truth = inp.env_success > 0.5
        flip = jax.random.uniform(key, truth.shape) < jnp.where(truth, fn, fp)
        return jnp.where(flip, ~truth, truth).astype(jnp.float32)

    return SuccessPrior(params=(jnp.float32(false_positive), jnp.float32(false_negative)),
                        success_fn=success_fn, name=f"noisy({false_positive:g},{false_negative:g})")


def no_success() -> SuccessPrior:
    """`none`: never reports success (FAC 'w/o success prior': no lambda*M_R reward, empty
    success buffer)."""
    return SuccessPrior(params=(), success_fn=lambda params, inp, key: jnp.zeros_like(inp.env_success),
                        name="none", active=False)
