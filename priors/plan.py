"""`plan` policy priors: the paper's real-robot code-as-policy prior. A plan is a list of
primitive skills in a small text format, one per line (`#` starts a comment):

    move_to ANCHOR DX DY DZ [tol T] [gain P]   # hand to ANCHOR + (DX, DY, DZ) metres
    grasp [steps N]                            # close the gripper, wait N steps (default 5)
    release [steps N]                          # open it

ANCHOR is `world` (absolute), `obj1` (state[4:7]), `obj2` (state[11:14]) or `goal`
(state[36:39]); targets follow the anchor as it moves. A `move_to` is done when the hand is
within `tol` (default 0.02 m); the last skill is held for the rest of the episode. The gripper
keeps the last grasp/release command (open at the start).

The plan compiles to arrays and runs as a pure policy whose progress lives in the rollout's
carry `(skill index, steps in skill, gripper command)`, so it jit/vmaps like any prior; plans
for several tasks are stacked and picked by task id.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

import mjx_envs
from priors.base import PolicyPrior

MOVE, GRASP, RELEASE, NOTHING = 0, 1, 2, 3
ANCHORS = {"world": 0, "obj1": 1, "obj2": 2, "goal": 3}
_ANCHOR_SLICES = ((4, 7), (11, 14), (36, 39))

# Plans written for our Franka drawer tasks; `make_policy("plan")` uses them by default.
DEFAULT_PLANS = {
    "drawer-open": """
        release steps 1
        move_to obj1 0 0 0.28 tol 0.04 gain 4     # above the handle
        move_to obj1 0 0 -0.02 tol 0.03 gain 4    # down to it
        move_to obj1 0 -0.1 -0.02 tol 0.005 gain 50   # pull (held)
    """,
    "drawer-close": """
        grasp steps 1
        move_to obj1 0 -0.075 0.3 tol 0.04 gain 10    # high, in front of the handle
        move_to obj1 0 -0.075 -0.02 tol 0.03 gain 10  # down
        move_to obj1 0 0.1 -0.02 tol 0.005 gain 25    # push it shut (held)
    """,
}


@struct.dataclass
class CompiledPlans:
    kind: jax.Array    # int32 [num_tasks, L]
    anchor: jax.Array  # int32 [num_tasks, L]
    offset: jax.Array  # float32 [num_tasks, L, 3]
    tol: jax.Array     # float32 [num_tasks, L]
    gain: jax.Array    # float32 [num_tasks, L]
    steps: jax.Array   # int32 [num_tasks, L]
    length: jax.Array  # int32 [num_tasks]


def parse_plan(text: str) -> list[dict]:
    """Text -> list of skills; raises ValueError naming the bad line."""
    skills = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].split()
        if not line:
            continue
        op, args = line[0], line[1:]
        try:
            if op == "move_to":
                if len(args) < 4 or args[0] not in ANCHORS:
                    raise ValueError(f"move_to needs ANCHOR DX DY DZ, ANCHOR in {list(ANCHORS)}")
                opts = _options(args[4:], {"tol": 0.02, "gain": 10.0})
                skills.append(dict(kind=MOVE, anchor=ANCHORS[args[0]],
                                   offset=[float(x) for x in args[1:4]], **opts, steps=0))
            elif op in ("grasp", "release"):
                opts = _options(args, {"steps": 5})
                skills.append(dict(kind=GRASP if op == "grasp" else RELEASE, anchor=0,
                                   offset=[0.0, 0.0, 0.0], tol=0.0, gain=0.0,
                                   steps=int(opts["steps"])))
            else:
                raise ValueError(f"unknown skill {op!r} (move_to, grasp, release)")
        except ValueError as e:
            raise ValueError(f"plan line {lineno} {raw.strip()!r}: {e}") from None
    if not skills:
        raise ValueError("a plan needs at least one skill")
    return skills


def _options(args: list[str], defaults: dict) -> dict:
    if len(args) % 2:
        raise ValueError(f"options come in pairs (name value), got {args}")
    out = dict(defaults)
    for name, val in zip(args[::2], args[1::2]):
        if name not in defaults:
            raise ValueError(f"unknown option {name!r}; allowed: {list(defaults)}")
        out[name] = float(val)
    return out


def compile_plans(plans: dict[str, str]) -> CompiledPlans:
    """{task: plan text} -> arrays indexed by mjx_envs.TASK_IDS ids (other tasks: no-op)."""
    parsed = {mjx_envs.task_id(t): parse_plan(p) for t, p in plans.items()}
    n_tasks, width = len(mjx_envs.TASK_IDS), max(len(s) for s in parsed.values())
    arr = {k: np.zeros((n_tasks, width), np.float32) for k in ("tol", "gain")}
    kind = np.full((n_tasks, width), NOTHING, np.int32)
    anchor = np.zeros((n_tasks, width), np.int32)
    steps = np.zeros((n_tasks, width), np.int32)
    offset = np.zeros((n_tasks, width, 3), np.float32)
    length = np.ones(n_tasks, np.int32)
    for t, skills in parsed.items():
        length[t] = len(skills)
        for i, s in enumerate(skills):
            kind[t, i], anchor[t, i], steps[t, i] = s["kind"], s["anchor"], s["steps"]
            offset[t, i], arr["tol"][t, i], arr["gain"][t, i] = s["offset"], s["tol"], s["gain"]
    return CompiledPlans(kind=jnp.asarray(kind), anchor=jnp.asarray(anchor),
                         offset=jnp.asarray(offset), tol=jnp.asarray(arr["tol"]),
                         gain=jnp.asarray(arr["gain"]), steps=jnp.asarray(steps),
                         length=jnp.asarray(length))


def _init_carry(params: CompiledPlans, inp):
    shape = inp.batch_shape
    return {"skill": jnp.zeros(shape, jnp.int32), "count": jnp.zeros(shape, jnp.int32),
            "grip": jnp.full(shape, -1.0, jnp.float32)}


def _act(params: CompiledPlans, inp, carry, key):
    del key
    s, t, i = inp.state, inp.task_id, carry["skill"]
    kind, anchor = params.kind[t, i], params.anchor[t, i]
    hand = s[..., 0:3]
    anchors = jnp.stack([jnp.zeros_like(hand)] + [s[..., a:b] for a, b in _ANCHOR_SLICES], -2)
    base = jnp.take_along_axis(anchors, anchor[..., None, None], axis=-2)[..., 0, :]
    target = base + params.offset[t, i]
    error = target - hand
    moving = kind == MOVE
    delta = jnp.where(moving[..., None], params.gain[t, i][..., None] * error, 0.0)
    grip = jnp.where(kind == GRASP, 1.0, jnp.where(kind == RELEASE, -1.0, carry["grip"]))
    count = carry["count"] + 1
    done = jnp.where(moving, jnp.linalg.norm(error, axis=-1) < params.tol[t, i],
                     count >= params.steps[t, i])
    last = i >= params.length[t] - 1
    advance = done & ~last
    action = jnp.concatenate([delta, grip[..., None]], axis=-1)
    action = jnp.where((kind == NOTHING)[..., None], 0.0, action)
    carry = {"skill": jnp.where(advance, i + 1, i), "count": jnp.where(advance, 0, count),
             "grip": grip}
    return action, carry


def plan_policy(plans: dict[str, str] | None = None) -> PolicyPrior:
    """A plan prior from {task: plan text} (default: DEFAULT_PLANS)."""
    return PolicyPrior(params=compile_plans(DEFAULT_PLANS if plans is None else plans),
                       act_fn=_act, init_carry_fn=_init_carry, name="plan")
