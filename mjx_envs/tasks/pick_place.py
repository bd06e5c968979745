"""pick-place: pick the puck up and hold it at a goal in the air
(metaworld/envs/sawyer_pick_place_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.puck import PuckTask

SUCCESS_RADIUS = 0.07  # Meta-World's pick-place success is looser than TARGET_RADIUS
PAD_MARGIN, XZ_MARGIN, OBJ_RADIUS = 0.05, 0.005, 0.015


class PickPlace(PuckTask):
    grip = (10.0, 200.0, 400.0)  # finger armature, damping, kp: see the module docstring
    # obj_low/high: Meta-World's rand_vec box, puck (x, y, z) then goal (x, y, z)
    spec = TaskSpec(name="pick-place", xml="puck.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.6, 0.02, -0.1, 0.8, 0.05),
                    obj_high=(0.1, 0.7, 0.02, 0.1, 0.9, 0.3), max_contacts=24)

    def caging(self, data, action, obj, obj_init) -> jax.Array:
        """Pick-place's own `_gripper_caging_reward` (it overrides Meta-World's shared one):
        signed pad-to-puck offsets in y, margins from the pads at reset, xz closeness, and the
        gripper effort once caged; averaged with the caging alone."""
        lp, rp = self.pads(data)
        right_margin = jnp.abs(jnp.abs(obj[1] - self.init_right_pad[1]) - PAD_MARGIN)
        left_margin = jnp.abs(jnp.abs(obj[1] - self.init_left_pad[1]) - PAD_MARGIN)
        right = reward_utils.tolerance(obj[1] - rp[1], bounds=(OBJ_RADIUS, PAD_MARGIN),
                                       margin=right_margin, sigmoid="long_tail")
        left = reward_utils.tolerance(lp[1] - obj[1], bounds=(OBJ_RADIUS, PAD_MARGIN),
                                      margin=left_margin, sigmoid="long_tail")
        y_caging = reward_utils.hamacher_product(left, right)
        xz = np.array([0, 2])
        tcp = self.tcp_center(data)
        xz_margin = jnp.linalg.norm(obj_init[xz] - self.init_tcp[xz]) - XZ_MARGIN
        xz_caging = reward_utils.tolerance(jnp.linalg.norm(tcp[xz] - obj[xz]),
                                           bounds=(0.0, XZ_MARGIN), margin=xz_margin,
                                           sigmoid="long_tail")
        closed = jnp.clip(action[-1], 0.0, 1.0)
        caging = reward_utils.hamacher_product(y_caging, xz_caging)
        gripping = jnp.where(caging > 0.97, closed, 0.0)
        return (reward_utils.hamacher_product(caging, gripping) + caging) / 2.0

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: hamacher(caging grasp, in_place); + 1 + 5 * in_place once the fingertips
        hold it 1 cm up with the gripper not shut; 10 within TARGET_RADIUS of the goal."""
        radius = reward_utils.TARGET_RADIUS
        obj, tcp_opened = obs[4:7], obs[3]
        target, obj_init = task["target_pos"], task["obj_init_pos"]
        obj_to_target = jnp.linalg.norm(obj - target)
        tcp_to_obj = jnp.linalg.norm(obj - self.tcp_center(data))
        in_place = reward_utils.tolerance(obj_to_target, bounds=(0.0, radius),
                                          margin=jnp.linalg.norm(obj_init - target),
                                          sigmoid="long_tail")
        grasped = self.caging(data, action, obj, obj_init)
        reward = reward_utils.hamacher_product(grasped, in_place)
        lifted = obj[2] - 0.01 > obj_init[2]
        reward = jnp.where((tcp_to_obj < 0.02) & (tcp_opened > 0) & lifted,
                           reward + 1.0 + 5.0 * in_place, reward)
        reward = jnp.where(obj_to_target < radius, 10.0, reward)
        grasp_success = self.touching(data, obj) & (tcp_opened > 0) & (obj[2] - 0.02 > obj_init[2])
        return reward, task_metrics(
            reward, success=obj_to_target <= SUCCESS_RADIUS, near_object=tcp_to_obj <= 0.03,
            grasp_success=grasp_success, grasp_reward=grasped, in_place_reward=in_place,
            obj_to_target=obj_to_target)
