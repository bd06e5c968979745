"""Value priors: the potential M_V(s) whose difference shapes FAC's reward."""

from __future__ import annotations

import jax.numpy as jnp

from priors.base import ValuePrior


def oracle(scale: float = 10.0) -> ValuePrior:
    """Hand-written upper-bound potential from the simulator state: a staged distance to goal,
    V = -scale * (||hand - obj|| + ||obj - goal||), where obj is the task's first object slot
    (handle, button, ...) and goal the visible goal. The reach stage dominates until the hand
    is at the object; then only moving the object to the goal raises V. `scale` 10 makes a
    1 cm step worth ~0.1 reward (the success reward is lambda = 100)."""

    def value_fn(params, inp):
        s = inp.state
        hand, obj, goal = s[..., 0:3], s[..., 4:7], s[..., 36:39]
        reach = jnp.linalg.norm(hand - obj, axis=-1)
        place = jnp.linalg.norm(obj - goal, axis=-1)
        return -params * (reach + place)

    return ValuePrior(params=jnp.float32(scale), value_fn=value_fn, name="oracle")


def no_value() -> ValuePrior:
    """`none`: M_V = 0, so the shaping term vanishes (the paper's 'w/o value prior')."""
    return ValuePrior(params=(), value_fn=lambda params, inp: jnp.zeros(inp.batch_shape),
                      name="none", active=False)
