"""drawer-open: pull the drawer out by its handle (metaworld/envs/sawyer_drawer_open_v3.py)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.drawer import HANDLE_FROM_COM, DrawerEnv

MAX_DIST = 0.2  # Meta-World's maxDist for drawer-open


class DrawerOpen(DrawerEnv):
    spec = TaskSpec(name="drawer-open", xml="drawer.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.9, 0.0), obj_high=(0.1, 0.9, 0.0), max_contacts=32)
    # target: the closed drawer's position pulled MAX_DIST out, at handle height
    target_offset = np.array([0.0, -0.16 - MAX_DIST, 0.09], np.float32)

    def init_qpos(self, qpos, task):
        return qpos.at[self._qadr_x].set(task["drawer_pos"][0]).at[self._qadr_slide].set(0.0)

    def object_obs(self, data, task):
        handle = self.drawer_link_pos(data) + HANDLE_FROM_COM
        return jnp.concatenate([handle, data.xquat[self._link], jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 5 * (caging(hand->handle, xy weighted) + opening(handle->target))."""
        target = task["target_pos"]
        gripper, handle = obs[:3], obs[4:7]
        handle_error = jnp.linalg.norm(handle - target)
        opening = reward_utils.tolerance(handle_error, bounds=(0.0, 0.02), margin=MAX_DIST,
                                         sigmoid="long_tail")
        handle_pos_init = target + jnp.array([0.0, MAX_DIST, 0.0])
        scale = jnp.array([3.0, 3.0, 1.0])
        gripper_error = (handle - gripper) * scale
        gripper_error_init = (handle_pos_init - self.init_tcp) * scale
        caging = reward_utils.tolerance(jnp.linalg.norm(gripper_error), bounds=(0.0, 0.01),
                                        margin=jnp.linalg.norm(gripper_error_init),
                                        sigmoid="long_tail")
        reward = 5.0 * (caging + opening)
        return reward, task_metrics(
            reward, success=handle_error <= 0.03,
            near_object=jnp.linalg.norm(handle - gripper) <= 0.03, grasp_success=obs[3] > 0,
            grasp_reward=caging, in_place_reward=opening, obj_to_target=handle_error)
