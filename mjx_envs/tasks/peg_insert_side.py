"""peg-insert-side: pick the peg up and push its head sideways into the block's hole
(metaworld/envs/sawyer_peg_insertion_side_v3.py). Assets: peg_insert_side.xml.

Gripper: the Sawyer's force-driven fingers (puck.SawyerGripTask). Meta-World's policy closes
(effort 0.6) from 15 cm above the peg while coming down on it.

Horizon 150 env steps (not 125): the policy first rises to 30 cm over the peg, and its noisy
runs need up to ~135 steps (50 resets, cpu: 1.00 / 0.96 with N(0, 0.1) within 125 steps, 1.00 /
1.00 within 150; Meta-World's Sawyer: 0.74 / 0.68 and 0.82 / 0.74, 0.86 / 0.84 within its 500).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.caging import gripper_caging_reward
from mjx_envs.tasks.puck import SawyerGripTask

TARGET_RADIUS = 0.07  # the class's own (Meta-World's default is 0.05)
# Meta-World's target: the block's position + this (inside the hole, 6.6 cm past its mouth)
TARGET_FROM_BOX = np.array([0.03, 0.0, 0.13], np.float32)
# obj_to_target weighs y and z double ("force agent to pick up object then insert")
SCALE = np.array([1.0, 2.0, 2.0], np.float32)
# Meta-World reads `peg_head_pos_init` after the hand reset but before it moves the peg to its
# draw: always the XML's peg (0, 0.6, 0.03) fallen to rest, whatever the draw (measured on its
# Sawyer). Its in-place margin uses this, so ours does too.
PEG_HEAD_INIT = np.array([-0.09998987, 0.6, 0.01489581], np.float32)
# Meta-World's lowest hand is 0.05, where the policy's "down at the peg" (hand within 2.5 cm of
# pegGrasp in z, 2.5 cm above the resting peg's) ends only because its squeezing pads lift the
# peg a little; ours hold it level, so the hand may go 3 mm lower (fingertips 2 mm over the table).
HAND_LOW_Z = 0.047
CORNERS = ("bottom_right_corner_collision_box_1", "top_left_corner_collision_box_1",
           "bottom_right_corner_collision_box_2", "top_left_corner_collision_box_2")


def rect_prism_tolerance(curr, zero, one):
    """Meta-World's `rect_prism_tolerance`: the product of curr's per-axis fractions from
    `zero` to `one` inside the box they span, 1 outside it."""
    lo, hi = jnp.minimum(zero, one), jnp.maximum(zero, one)
    inside = jnp.all((lo <= curr) & (curr <= hi))
    return jnp.where(inside, jnp.prod((curr - zero) / (one - zero)), 1.0)


class PegInsertSide(SawyerGripTask):
    # obj_low/high: Meta-World's rand_vec box, peg (x, y, z) then block (x, y, z). Its redraw
    # while the two are < 0.1 m apart in xy never fires with these boxes (>= 0.25 m).
    spec = TaskSpec(name="peg-insert-side", xml="peg_insert_side.xml",
                    hand_init=(0.0, 0.6, 0.2), hand_low=(-0.5, 0.40, HAND_LOW_Z),
                    hand_high=(0.5, 1.0, 0.5),
                    obj_low=(0.0, 0.5, 0.02, -0.35, 0.4, -0.001),
                    obj_high=(0.2, 0.7, 0.02, -0.25, 0.7, 0.001),
                    max_contacts=56)
    # max_contacts: twice the C engine's peak, 28 (expert; 20 and 8 with half / all actions
    # random; python -m experiments.physics_limits --tasks peg-insert-side --impls cpu)
    # the 0.1 kg peg: with the scene's pad contacts the squeezing pads sink 1.5 cm into it and
    # meet (SawyerGripTask.pad_contact)
    pad_contact = (0.01, 0.99, 0.999, 0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_peg = self.qpos_adr("peg_free")
        self._qadr_box = [self.qpos_adr(j) for j in ("box_x", "box_y", "box_z")]
        self._box0 = m.body("box_base").pos.astype(np.float32)
        self._peg = m.body("peg").id
        self._grasp = m.site("pegGrasp").id
        self._head = m.site("pegHead").id
        self._corners = np.array([m.site(n).id for n in CORNERS])

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        low, high = np.array(self.spec.obj_low), np.array(self.spec.obj_high)
        vec = jax.random.uniform(key, (6,), minval=low, maxval=high).astype(jnp.float32)
        peg, box = vec[:3], vec[3:]
        return {"rand_vec": vec, "obj_init_pos": peg, "box_pos": box,
                "target_pos": box + jnp.asarray(TARGET_FROM_BOX)}

    def init_qpos(self, qpos, task):
        a = self._qadr_peg
        qpos = (qpos.at[a:a + 3].set(task["obj_init_pos"])
                .at[a + 3:a + 7].set(jnp.array([1.0, 0.0, 0.0, 0.0])))
        off = task["box_pos"] - jnp.asarray(self._box0)
        for i, adr in enumerate(self._qadr_box):
            qpos = qpos.at[adr].set(off[i])
        return qpos

    def object_obs(self, data, task):
        # pegGrasp's position, and its frame (the peg body's) as scipy's (x, y, z, w)
        q = data.xquat[self._peg]
        q = jnp.where(q[0] < 0, -q, q)
        return jnp.concatenate([data.site_xpos[self._grasp], q[1:], q[:1], jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: hamacher(caging grasp (1 once lifted), in_place(head -> target, y and z
        weighed double) x the two collision prisms in front of the hole); + 1 + 5 * in_place
        once lifted with the fingertips within 8 cm and the gripper not shut; 10 within
        TARGET_RADIUS."""
        obj, tcp_opened = obs[4:7], obs[3]
        target, obj_init = task["target_pos"], task["obj_init_pos"]
        tcp = self.tcp_center(data)
        head = data.site_xpos[self._head]
        tcp_to_obj = jnp.linalg.norm(obj - tcp)
        scale = jnp.asarray(SCALE)
        obj_to_target = jnp.linalg.norm((head - target) * scale)
        margin = jnp.linalg.norm((jnp.asarray(PEG_HEAD_INIT) - target) * scale)
        ip_orig = reward_utils.tolerance(obj_to_target, bounds=(0.0, TARGET_RADIUS),
                                         margin=margin, sigmoid="long_tail")
        c = data.site_xpos[jnp.asarray(self._corners)]
        boxes = reward_utils.hamacher_product(rect_prism_tolerance(head, zero=c[2], one=c[3]),
                                              rect_prism_tolerance(head, zero=c[0], one=c[1]))
        in_place = reward_utils.hamacher_product(ip_orig, boxes)
        grasped = gripper_caging_reward(self, data, action, obj, obj_init, obj_radius=0.0075,
                                        pad_success_thresh=0.03, object_reach_radius=0.01,
                                        xz_thresh=0.005, high_density=True)
        lifted = (tcp_to_obj < 0.08) & (tcp_opened > 0) & (obj[2] - 0.01 > obj_init[2])
        grasped = jnp.where(lifted, 1.0, grasped)
        reward = reward_utils.hamacher_product(grasped, in_place)
        reward = jnp.where(lifted, reward + 1.0 + 5.0 * in_place, reward)
        reward = jnp.where(obj_to_target <= TARGET_RADIUS, 10.0, reward)
        grasp_success = (tcp_to_obj < 0.02) & (tcp_opened > 0) & (obj[2] - 0.01 > obj_init[2])
        return reward, task_metrics(
            reward, success=obj_to_target <= TARGET_RADIUS, near_object=tcp_to_obj <= 0.03,
            grasp_success=grasp_success, grasp_reward=grasped, in_place_reward=in_place,
            obj_to_target=obj_to_target)
