"""`expert` policy priors: Meta-World's scripted policies (`metaworld/policies/sawyer_*_v3_policy.py`)
rewritten as pure, branch-free JAX functions of the 39-float state, one per task.

An expert maps state [..., 39] -> action [..., 4]; `EXPERTS` registers them by task name and
`expert_action` dispatches on the task id, so one prior serves a multi-task batch.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp

import mjx_envs

Expert = Callable[[jax.Array], jax.Array]
EXPERTS: dict[str, Expert] = {}


def register(task: str):
    def deco(fn: Expert) -> Expert:
        EXPERTS[task] = fn
        return fn
    return deco


def move(hand: jax.Array, to: jax.Array, p: float) -> jax.Array:
    """Meta-World's `move`: a P-controller on the hand target (the env clips to [-1, 1])."""
    return p * (to - hand)


def _action(delta: jax.Array, grab) -> jax.Array:
    grab = jnp.broadcast_to(jnp.asarray(grab, jnp.float32), delta.shape[:-1])
    return jnp.concatenate([delta, grab[..., None]], axis=-1)


def _where(cond, a, b):
    return jnp.where(cond[..., None], a, b)


@register("drawer-open")
def drawer_open(s: jax.Array) -> jax.Array:
    """Above the handle, drop to it, then pull it out with a stiff gain; gripper open."""
    hand, handle = s[..., :3], s[..., 4:7] + jnp.array([0.0, 0.0, -0.02])
    far_xy = jnp.linalg.norm(hand[..., :2] - handle[..., :2], axis=-1) > 0.06
    high = jnp.abs(hand[..., 2] - handle[..., 2]) > 0.04
    above = move(hand, handle + jnp.array([0.0, 0.0, 0.3]), 4.0)
    down = move(hand, handle, 4.0)
    pull = move(hand, handle + jnp.array([0.0, -0.06, 0.0]), 50.0)
    delta = _where(far_xy, above, _where(high, down, pull))
    return _action(delta, -1.0)


@register("drawer-close")
def drawer_close(s: jax.Array) -> jax.Array:
    """Rise, come in front of the handle high, drop, then push it shut; gripper closed."""
    hand, handle = s[..., :3], s[..., 4:7] + jnp.array([0.0, 0.0, -0.02])
    in_front = hand[..., 1] > handle[..., 1]
    low = hand[..., 2] < handle[..., 2] + 0.23
    rise = jnp.stack([hand[..., 0], hand[..., 1], handle[..., 2] + 0.5], axis=-1)
    over = handle + jnp.array([0.0, -0.075, 0.23])
    high = jnp.abs(hand[..., 2] - handle[..., 2]) > 0.04
    drop = handle + jnp.array([0.0, -0.075, 0.0])
    to = _where(in_front, _where(low, rise, over), _where(high, drop, handle))
    return _action(move(hand, to, 25.0), 1.0)


@register("button-press-topdown")
def button_press_topdown(s: jax.Array) -> jax.Array:
    """Above the button (10 cm up) until within 4 cm in xy, then straight onto it; gripper closed."""
    hand, button = s[..., :3], s[..., 4:7]
    far_xy = jnp.linalg.norm(hand[..., :2] - button[..., :2], axis=-1) > 0.04
    to = _where(far_xy, button + jnp.array([0.0, 0.0, 0.1]), button)
    return _action(move(hand, to, 25.0), 1.0)


def expert_action(state: jax.Array, task_id: jax.Array) -> jax.Array:
    """Each row's expert by its task id (rows of tasks without an expert get zeros)."""
    out = jnp.zeros(state.shape[:-1] + (mjx_envs.ACTION_SIZE,), jnp.float32)
    for name, fn in EXPERTS.items():
        mine = task_id == mjx_envs.task_id(name)
        out = _where(mine, fn(state).astype(jnp.float32), out)
    return jnp.clip(out, -1.0, 1.0)
