"""The puck tasks' shared base (reach, push, pick-place: metaworld/envs/sawyer_{reach,push,
pick_place}_v3.py): Meta-World's free puck (assets/puck.xml) and its joint object/goal draw."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_envs.base import FrankaTaskEnv, force_grip_ctrl

# Meta-World redraws until the puck and the goal are this far apart in xy.
MIN_OBJ_GOAL_XY = 0.15
# Fixed number of candidate draws standing in for its rejection loop (jit needs a static
# count); with these ranges a draw is rejected ~5% of the time, so all 16 fail ~never.
DRAWS = 16
REST_Z = 0.02  # the puck's centre resting on the table (Meta-World's obj_init_pos z)


class PuckTask(FrankaTaskEnv):
    """A task with Meta-World's puck as object 1. Subclasses give `spec` with `goal_low/high`
    packed after the object's box in obj_low/high (6 numbers, Meta-World's rand_vec) and their
    own `evaluate`."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_obj = self.qpos_adr("obj_free")
        self._obj = m.body("obj").id
        # Meta-World's pads at reset (pick-place's caging margins), after the hand settled. Its
        # leftpad is the +y finger: the Franka's right finger.
        d = mujoco.MjData(m)
        d.qpos[:] = self._qpos_settled
        mujoco.mj_forward(m, d)
        self.init_left_pad = d.xpos[m.body("right_finger").id].astype(np.float32)
        self.init_right_pad = d.xpos[m.body("left_finger").id].astype(np.float32)

    def _gripper_ctrl(self, close: jax.Array) -> jax.Array:
        """hammer's force grip (assets/force_grip.xml): see puck.xml."""
        return force_grip_ctrl(self, close)

    def draw_obj_and_goal(self, key: jax.Array) -> tuple[jax.Array, jax.Array]:
        """(puck position, goal): the first of DRAWS uniform 6-vectors whose two xy points are
        at least MIN_OBJ_GOAL_XY apart, as Meta-World's redraw loop."""
        low, high = np.array(self.spec.obj_low), np.array(self.spec.obj_high)
        vecs = jax.random.uniform(key, (DRAWS, 6), minval=low, maxval=high).astype(jnp.float32)
        ok = jnp.linalg.norm(vecs[:, :2] - vecs[:, 3:5], axis=-1) >= MIN_OBJ_GOAL_XY
        vec = vecs[jnp.argmax(ok)]  # the first acceptable one (index 0 if none is)
        return vec[:3], vec[3:]

    def init_qpos(self, qpos, task):
        a = self._qadr_obj
        return (qpos.at[a:a + 3].set(task["obj_init_pos"])
                .at[a + 3:a + 7].set(jnp.array([1.0, 0.0, 0.0, 0.0])))

    def object_obs(self, data, task):
        # Meta-World's puck quaternion is scipy's as_quat of the geom frame: (x, y, z, w)
        q = data.xquat[self._obj]
        q = jnp.where(q[0] < 0, -q, q)
        return jnp.concatenate([data.xpos[self._obj], q[1:], q[:1], jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def pads(self, data) -> tuple[jax.Array, jax.Array]:
        """(Meta-World's leftpad, rightpad): the +y finger first."""
        left, right = self.finger_pos(data)
        return right, left

    def touching(self, data, obj: jax.Array) -> jax.Array:
        """Stands in for Meta-World's `touching_main_object` (a pad-puck contact), which our
        backends' data do not expose alike: both pads within 1 cm of the puck's sides (y) and
        the fingertip centre within the puck's height and radius of it (x, z)."""
        lp, rp = self.pads(data)
        side = 0.02 + 0.01
        tcp = self.tcp_center(data)
        return ((jnp.abs(lp[1] - obj[1]) <= side) & (jnp.abs(obj[1] - rp[1]) <= side)
                & (jnp.linalg.norm((tcp - obj)[jnp.array([0, 2])]) <= 0.03))
