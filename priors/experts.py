"""`expert` policy priors: Meta-World's scripted policies (`metaworld/policies/sawyer_*_v3_policy.py`)
rewritten as pure, branch-free JAX functions of the 39-float state, one per task.

An expert maps state [..., 39] -> action [..., 4]; `EXPERTS` registers each under the name of
the Meta-World policy it ports, the name a task's registry entry gives (`mjx_envs.registry`).
`expert_for(task)` looks one up; `expert_action` dispatches on the task id, so one prior serves
a multi-task batch.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp

import mjx_envs

Expert = Callable[[jax.Array], jax.Array]
EXPERTS: dict[str, Expert] = {}  # Meta-World policy class name -> its JAX port


def register_expert(policy: str):
    """Registers a port of Meta-World's scripted policy class `policy`."""
    def deco(fn: Expert) -> Expert:
        EXPERTS[policy] = fn
        return fn
    return deco


def expert_for(task: str) -> Expert | None:
    """`task`'s expert: the port of the Meta-World policy its registry entry names (None where
    none is ported)."""
    return EXPERTS.get(mjx_envs.task_entry(task).policy)


def move(hand: jax.Array, to: jax.Array, p: float) -> jax.Array:
    """Meta-World's `move`: a P-controller on the hand target (the env clips to [-1, 1])."""
    return p * (to - hand)


def _action(delta: jax.Array, grab) -> jax.Array:
    grab = jnp.broadcast_to(jnp.asarray(grab, jnp.float32), delta.shape[:-1])
    return jnp.concatenate([delta, grab[..., None]], axis=-1)


def _where(cond, a, b):
    return jnp.where(cond[..., None], a, b)


@register_expert("SawyerDrawerOpenV3Policy")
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


@register_expert("SawyerDrawerCloseV3Policy")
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


@register_expert("SawyerButtonPressTopdownV3Policy")
def button_press_topdown(s: jax.Array) -> jax.Array:
    """Above the button (10 cm up) until within 4 cm in xy, then straight onto it; gripper closed."""
    hand, button = s[..., :3], s[..., 4:7]
    far_xy = jnp.linalg.norm(hand[..., :2] - button[..., :2], axis=-1) > 0.04
    to = _where(far_xy, button + jnp.array([0.0, 0.0, 0.1]), button)
    return _action(move(hand, to, 25.0), 1.0)


@register_expert("SawyerWindowCloseV3Policy")
def window_close(s: jax.Array) -> jax.Array:
    """Above a point 3 cm beside/in front of the handle, drop 8 cm below it, then push along -x."""
    hand, wndw = s[..., :3], s[..., 4:7] + jnp.array([0.03, -0.03, -0.08])
    far_xy = jnp.linalg.norm(hand[..., :2] - wndw[..., :2], axis=-1) > 0.04
    high = jnp.abs(hand[..., 2] - wndw[..., 2]) > 0.02
    to = _where(far_xy, wndw + jnp.array([0.0, 0.0, 0.25]),
                _where(high, wndw, wndw + jnp.array([-0.1, 0.0, 0.0])))
    return _action(move(hand, to, 25.0), 1.0)


@register_expert("SawyerDoorOpenV3Policy")
def door_open(s: jax.Array) -> jax.Array:
    """Above the gap between handle and door, drop to handle height, then pull the handle round."""
    hand, door = s[..., :3], s[..., 4:7] + jnp.array([-0.05, 0.0, 0.0])
    far_xy = jnp.linalg.norm(hand[..., :2] - door[..., :2], axis=-1) > 0.12
    high = jnp.abs(hand[..., 2] - door[..., 2]) > 0.04
    to = _where(far_xy, door + jnp.array([0.06, 0.02, 0.2]),
                _where(high, door + jnp.array([0.06, 0.02, 0.0]), door))
    return _action(move(hand, to, 25.0), 1.0)


@register_expert("SawyerDoorUnlockV3Policy")
def door_unlock(s: jax.Array) -> jax.Array:
    """Come down and in front of the lock (diagonally while high), then sweep it level along +x."""
    hand, lock = s[..., :3], s[..., 4:7] + jnp.array([-0.04, -0.02, -0.03])
    far_xy = jnp.linalg.norm(hand[..., :2] - lock[..., :2], axis=-1) > 0.02
    high = hand[..., 2] > 0.15
    to = _where(far_xy, _where(high, hand + jnp.array([0.0, -0.1, -0.1]), lock),
                lock + jnp.array([0.1, 0.0, 0.01]))
    return _action(move(hand, to, 25.0), 1.0)


@register_expert("SawyerBinPickingV3Policy")
def bin_picking(s: jax.Array) -> jax.Array:
    """Above the cube (y pulled to the bin's middle band), down, grip at 0.6, lift to 15 cm, carry
    to above the goal bin at 18 cm, then lower into it."""
    hand = s[..., :3]
    cube = s[..., 4:7] + jnp.array([0.0, 0.0, 0.03])
    cube = cube.at[..., 1].set(jnp.clip(cube[..., 1], 0.675, 0.725))
    bin_pos = jnp.array([0.12, 0.7, 0.02])
    far_cube = jnp.linalg.norm(hand[..., :2] - cube[..., :2], axis=-1) > 0.02
    off_z = jnp.abs(hand[..., 2] - cube[..., 2]) > 0.01
    far_bin = jnp.linalg.norm(hand[..., :2] - bin_pos[:2], axis=-1) > 0.02
    low = hand[..., 2] < 0.15
    carry = _where(low, hand + jnp.array([0.0, 0.0, 0.1]),
                   jnp.broadcast_to(jnp.array([0.12, 0.7, 0.18]), hand.shape))
    to = _where(far_cube, cube + jnp.array([0.0, 0.0, 0.15]),
                _where(off_z, cube, _where(far_bin, carry, jnp.broadcast_to(bin_pos, hand.shape))))
    release = far_cube | (jnp.abs(hand[..., 2] - cube[..., 2]) > 0.02)
    return _action(move(hand, to, 25.0), jnp.where(release, -1.0, 0.6))


@register_expert("SawyerHammerV3Policy")
def hammer(s: jax.Array) -> jax.Array:
    """Above a point 4 cm behind the hammer's origin on the handle, drop onto it closing at 0.8
    once within 10 cm, then carry it level to x 0.05, z 0.16 and along +y onto the nail."""
    hand = s[..., :3]
    grip_at = s[..., 4:7] + jnp.array([-0.04, 0.0, -0.01])
    goal = jnp.array([0.05, 0.71, 0.16])
    far_xy = jnp.linalg.norm(hand[..., :2] - grip_at[..., :2], axis=-1) > 0.04
    dz = jnp.abs(hand[..., 2] - grip_at[..., 2])
    drop = (dz > 0.05) & (grip_at[..., 2] < 0.03)
    off_goal_xz = jnp.linalg.norm(hand[..., ::2] - goal[::2], axis=-1) > 0.02
    level = jnp.stack([jnp.broadcast_to(goal[0], hand.shape[:-1]), hand[..., 1],
                       jnp.broadcast_to(goal[2], hand.shape[:-1])], axis=-1)
    to = _where(far_xy, grip_at + jnp.array([0.0, 0.0, 0.1]),
                _where(drop, grip_at + jnp.array([0.0, 0.0, 0.03]),
                       _where(off_goal_xz, level, jnp.broadcast_to(goal, hand.shape))))
    return _action(move(hand, to, 10.0), jnp.where(far_xy | (dz > 0.1), 0.0, 0.8))


@register_expert("SawyerWindowOpenV3Policy")
def window_open(s: jax.Array) -> jax.Array:
    """Above a point 3 cm behind/in front of the handle, drop 8 cm below it, then push along +x."""
    hand, wndw = s[..., :3], s[..., 4:7] + jnp.array([-0.03, -0.03, -0.08])
    far_xy = jnp.linalg.norm(hand[..., :2] - wndw[..., :2], axis=-1) > 0.04
    high = jnp.abs(hand[..., 2] - wndw[..., 2]) > 0.02
    to = _where(far_xy, wndw + jnp.array([0.0, 0.0, 0.3]),
                _where(high, wndw, wndw + jnp.array([0.1, 0.0, 0.0])))
    return _action(move(hand, to, 25.0), 1.0)


@register_expert("SawyerReachV3Policy")
def reach(s: jax.Array) -> jax.Array:
    """Straight at the goal with a soft gain; gripper effort 0."""
    return _action(move(s[..., :3], s[..., 36:39], 5.0), 0.0)


@register_expert("SawyerPushV3Policy")
def push(s: jax.Array) -> jax.Array:
    """Above the puck (0.5 cm behind it in x) at 20 cm, down to 3 cm over it, then to the goal;
    grab effort 0.6 once within 2 cm in xy and 10 cm in z."""
    hand, obj, goal = s[..., :3], s[..., 4:7], s[..., 36:39]
    puck = obj + jnp.array([-0.005, 0.0, 0.0])
    far_xy = jnp.linalg.norm(hand[..., :2] - puck[..., :2], axis=-1) > 0.02
    high = jnp.abs(hand[..., 2] - puck[..., 2]) > 0.04
    to = _where(far_xy, puck + jnp.array([0.0, 0.0, 0.2]),
                _where(high, puck + jnp.array([0.0, 0.0, 0.03]), goal))
    release = ((jnp.linalg.norm(hand[..., :2] - obj[..., :2], axis=-1) > 0.02)
               | (jnp.abs(hand[..., 2] - obj[..., 2]) > 0.10))
    return _action(move(hand, to, 10.0), jnp.where(release, 0.0, 0.6))


@register_expert("SawyerPickPlaceV3Policy")
def pick_place(s: jax.Array) -> jax.Array:
    """Above the puck (0.5 cm behind it in x) at 10 cm, down to 3 cm over it while it is on the
    table, hold still until the gripper reads <= 0.73, then to the goal; grab effort 1 within
    7 cm of the puck."""
    hand, gripper, obj, goal = s[..., :3], s[..., 3], s[..., 4:7], s[..., 36:39]
    puck = obj + jnp.array([-0.005, 0.0, 0.0])
    far_xy = jnp.linalg.norm(hand[..., :2] - puck[..., :2], axis=-1) > 0.02
    drop = (jnp.abs(hand[..., 2] - puck[..., 2]) > 0.05) & (puck[..., 2] < 0.04)
    to = _where(far_xy, puck + jnp.array([0.0, 0.0, 0.1]),
                _where(drop, puck + jnp.array([0.0, 0.0, 0.03]),
                       _where(gripper > 0.73, hand, goal)))
    near = jnp.linalg.norm(hand - obj, axis=-1) < 0.07
    return _action(move(hand, to, 10.0), jnp.where(near, 1.0, 0.0))


@register_expert("SawyerPegInsertionSideV3Policy")
def peg_insert_side(s: jax.Array) -> jax.Array:
    """30 cm above the peg, down to it, then (holding, effort 0.6 within 4 cm in xy and 15 cm
    in z) to 40 cm in front of the hole at z 0.16 and, once the peg is within 3 cm of that line
    in (y, z), along it to x = -0.35."""
    hand, peg, goal = s[..., :3], s[..., 4:7], s[..., 36:39]
    hole = jnp.stack([jnp.full_like(goal[..., 1], -0.35), goal[..., 1],
                      jnp.full_like(goal[..., 1], 0.16)], axis=-1)
    far_xy = jnp.linalg.norm(hand[..., :2] - peg[..., :2], axis=-1) > 0.04
    high = jnp.abs(hand[..., 2] - peg[..., 2]) > 0.025
    off_line = jnp.linalg.norm(peg[..., 1:] - hole[..., 1:], axis=-1) > 0.03
    to = _where(far_xy, peg + jnp.array([0.0, 0.0, 0.3]),
                _where(high, peg, _where(off_line, hole + jnp.array([0.4, 0.0, 0.0]), hole)))
    release = far_xy | (jnp.abs(hand[..., 2] - peg[..., 2]) > 0.15)
    return _action(move(hand, to, 25.0), jnp.where(release, -1.0, 0.6))


def expert_action(state: jax.Array, task_id: jax.Array) -> jax.Array:
    """Each row's expert by its task id (rows of tasks without an expert get zeros)."""
    out = jnp.zeros(state.shape[:-1] + (mjx_envs.ACTION_SIZE,), jnp.float32)
    for entry in mjx_envs.REGISTRY:
        if entry.policy in EXPERTS:
            fn = EXPERTS[entry.policy]
            out = _where(task_id == entry.id, fn(state).astype(jnp.float32), out)
    return jnp.clip(out, -1.0, 1.0)
