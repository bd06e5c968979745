"""`priors.from_callable(fn, kind)`: any Python callable (NumPy, PyTorch, an API client) as a prior,
through `jax.pure_callback`, so a real VLM success detector or a real VIP model plugs in.

The callable gets NumPy arrays with all batch axes kept: `fn(state [..., 39], task_id [...])`,
or `fn(pixels [..., 84, 84, C], task_id)` with `reads="pixels"`, and returns an action
[..., 4] (policy), a value [...] (value) or a 0/1 flag [...] (success). It runs on the host:
fine for a detector, slow inside a fast loop (each call leaves the device).
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import ACTION_SIZE
from priors.base import PRIOR_KINDS, PolicyPrior, SuccessPrior, ValuePrior


def from_callable(fn: Callable, kind: str = "policy", *, reads: str = "state",
                  name: str = "callable"):
    if kind not in PRIOR_KINDS:
        raise ValueError(f"kind must be one of {PRIOR_KINDS}, got {kind!r}")
    if reads not in ("state", "pixels"):
        raise ValueError(f"reads must be 'state' or 'pixels', got {reads!r}")

    def call(inp):
        x = inp.pixels if reads == "pixels" else inp.state
        if x is None:
            raise ValueError(f"callable prior {name!r} reads pixels; the PriorInput has none")
        batch = inp.batch_shape
        out_shape = batch + (ACTION_SIZE,) if kind == "policy" else batch
        spec = jax.ShapeDtypeStruct(out_shape, jnp.float32)
        feature_dims = 3 if reads == "pixels" else 1

        def on_host(a, t):  # under vmap the arrays carry extra leading axes
            b = np.broadcast_shapes(a.shape[:a.ndim - feature_dims], t.shape)
            out = np.asarray(fn(a, np.broadcast_to(t, b)), np.float32)
            return out.reshape(b + ((ACTION_SIZE,) if kind == "policy" else ()))

        return jax.pure_callback(on_host, spec, x, inp.task_id, vmap_method="expand_dims")

    if kind == "policy":
        return PolicyPrior(params=(), act_fn=lambda p, inp, c, k: (call(inp), c), name=name,
                           reads=reads)
    if kind == "value":
        return ValuePrior(params=(), value_fn=lambda p, inp: call(inp), name=name, reads=reads)
    return SuccessPrior(params=(), success_fn=lambda p, inp, k: call(inp), name=name,
                        reads=reads)
