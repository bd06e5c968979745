"""The puck tasks' shared base (reach, push, pick-place: metaworld/envs/sawyer_{reach,push,
pick_place}_v3.py): Meta-World's free puck (assets/puck.xml) and its joint object/goal draw."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_envs.base import FINGER_TRAVEL, FrankaTaskEnv

# Meta-World redraws until the puck and the goal are this far apart in xy.
MIN_OBJ_GOAL_XY = 0.15
# Fixed number of candidate draws standing in for its rejection loop (jit needs a static
# count); with these ranges a draw is rejected ~5% of the time, so all 16 fail ~never.
DRAWS = 16
REST_Z = 0.02  # the puck's centre resting on the table (Meta-World's obj_init_pos z)
# The Sawyer's gripper (metaworld/assets/objects/assets/xyz_base.xml, sawyer_*_v3.xml): finger
# slides with armature 100 and damping 1000, position actuators kp 400 aimed at +-effort (m),
# far past the 4 cm travel: (armature, damping, kp).
SAWYER_GRIP = (100.0, 1000.0, 400.0)
PAD_SOLMIX = 1e3  # pads' weight when MuJoCo mixes two geoms' solref / solimp (the object's: 1)


class SawyerGripTask(FrankaTaskEnv):
    """A task whose Meta-World policy relies on the Sawyer's force-driven fingers (the puck
    tasks, peg-insert-side): `tune_model` gives the Panda's fingers the armature, damping and
    servo gain `grip` = (armature, damping, kp), the Sawyer's unless a task sets its own, and
    `_gripper_ctrl` maps the action the Sawyer's way. The task's XML couples the two fingers
    (as the real Franka's)."""

    grip: tuple[float, float, float] = SAWYER_GRIP
    # (solref timeconst, solimp dmin, dmax, width) of the pads' contacts, or None for the
    # scene's: a light object squeezed by the fingers' ~240 N needs impedance near 1, else the
    # pads sink through it (the soft-constraint regulariser scales with the object's inverse
    # mass). The pads' solmix makes their values win over the object's.
    pad_contact: tuple[float, float, float, float] | None = None
    # half-width (m, along the hand's x) of the pads, or None for the Panda's 0.009; the
    # Sawyer's pads are 0.015
    pad_half_width: float | None = None

    def tune_model(self, m: mujoco.MjModel) -> None:
        """Sawyer-like finger dynamics on the Panda's fingers: Meta-World's push and
        pick-place policies start closing 10 / 7 cm above the puck (hand height), its
        peg-insert-side policy 15 cm above the peg, and only
        force-driven fingers slowed by armature and damping come down around it before they
        squeeze; the Panda's position servo closes in ~1 step, on top of it. Then the
        task's pad width and pad contacts (`pad_half_width`, `pad_contact`), where it sets
        them."""
        armature, damping, kp = self.grip
        for name in ("finger_left", "finger_right"):
            dof = m.jnt_dofadr[m.joint(name).id]
            m.dof_armature[dof] = armature
            m.dof_damping[dof] = damping
            a = m.actuator(name).id
            m.actuator_gainprm[a, 0] = kp
            m.actuator_biasprm[a, :3] = (0.0, -kp, 0.0)
            m.actuator_ctrlrange[a] = (FINGER_TRAVEL - 1.0, FINGER_TRAVEL + 1.0)
        if self.pad_half_width is not None:
            for name in ("left_pad", "right_pad"):
                m.geom_size[m.geom(name).id, 0] = self.pad_half_width
        if self.pad_contact is not None:
            timeconst, dmin, dmax, width = self.pad_contact
            for name in ("left_pad", "right_pad"):
                g = m.geom(name).id
                m.geom_solref[g, 0] = timeconst
                m.geom_solimp[g, :3] = (dmin, dmax, width)
                m.geom_solmix[g] = PAD_SOLMIX
        # constraint softness is scaled by the compiled inverse weights: recompute them for the
        # heavier fingers (else the joint limits barely hold them)
        mujoco.mj_setConst(m, mujoco.MjData(m))

    def _gripper_ctrl(self, close: jax.Array) -> jax.Array:
        """The Sawyer's mapping: each finger's target is `effort` metres past open
        (FINGER_TRAVEL - effort on the Panda's joint, where 0.04 is open), so effort 0 holds
        the gripper open with ~0 N, 1 squeezes with ~400 N."""
        ctrl = jnp.zeros(self.mj_model.nu, jnp.float32)
        target = FINGER_TRAVEL - jnp.asarray(close, jnp.float32)
        return ctrl.at[jnp.array(self._finger_act)].set(target)

    def pads(self, data) -> tuple[jax.Array, jax.Array]:
        """(Meta-World's leftpad, rightpad): the +y finger first."""
        left, right = self.finger_pos(data)
        return right, left


class PuckTask(SawyerGripTask):
    """A task with Meta-World's puck as object 1. Subclasses give `spec` with `goal_low/high`
    packed after the object's box in obj_low/high (6 numbers, Meta-World's rand_vec) and their
    own `evaluate_state`.

    Gripper: the Sawyer's force-driven fingers (`tune_model`, `_gripper_ctrl`) on the Panda's,
    coupled as the real Franka's (puck.xml). `grip` (armature, damping, kp) is the Sawyer's
    unless a task sets its own: with our 1.8 cm-wide pads (the Sawyer's are 3 cm) the closing
    speed decides whether the puck ends up centred in the grip; see push.py, pick_place.py."""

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

    def draw_obj_and_goal(self, key: jax.Array) -> tuple[jax.Array, jax.Array]:
        """(puck position, goal): the first of DRAWS uniform 6-vectors whose two xy points are
        at least MIN_OBJ_GOAL_XY apart, as Meta-World's redraw loop."""
        low, high = np.array(self.spec.obj_low), np.array(self.spec.obj_high)
        vecs = jax.random.uniform(key, (DRAWS, 6), minval=low, maxval=high).astype(jnp.float32)
        ok = jnp.linalg.norm(vecs[:, :2] - vecs[:, 3:5], axis=-1) >= MIN_OBJ_GOAL_XY
        vec = vecs[jnp.argmax(ok)]  # the first acceptable one (index 0 if none is)
        return vec[:3], vec[3:]

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        """Meta-World's rand_vec (puck then goal) and the puck's start and goal drawn from it."""
        obj, goal = self.draw_obj_and_goal(key)
        return {"rand_vec": jnp.concatenate([obj, goal]), "obj_init_pos": obj,
                "target_pos": goal}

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

    def touching(self, data, obj: jax.Array) -> jax.Array:
        """Stands in for Meta-World's `touching_main_object` (a pad-puck contact), which our
        backends' data do not expose alike: both pads within 1 cm of the puck's sides (y) and
        the fingertip centre within the puck's height and radius of it (x, z)."""
        lp, rp = self.pads(data)
        side = 0.02 + 0.01
        tcp = self.tcp_center(data)
        return ((jnp.abs(lp[1] - obj[1]) <= side) & (jnp.abs(obj[1] - rp[1]) <= side)
                & (jnp.linalg.norm((tcp - obj)[jnp.array([0, 2])]) <= 0.03))
