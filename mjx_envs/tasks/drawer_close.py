"""drawer-close: push the pulled-out drawer shut (metaworld/envs/sawyer_drawer_close_v3.py)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.drawer import HANDLE_FROM_COM, DrawerEnv

MAX_DIST = 0.15  # how far the drawer starts pulled out
HANDLE_REACH_RADIUS = 0.005
# drawer-close's observed handle point sits 5 cm higher than drawer-open's
HANDLE_OBS = HANDLE_FROM_COM + np.array([0.0, 0.0, 0.05], np.float32)


class DrawerClose(DrawerEnv):
    spec = TaskSpec(name="drawer-close", xml="drawer.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.9, 0.0), obj_high=(0.1, 0.9, 0.0), max_contacts=32)
    target_offset = np.array([0.0, -0.16, 0.09], np.float32)  # the closed drawer's handle

    def sample_task(self, key):
        task = super().sample_task(key)
        # Meta-World re-reads obj_init_pos after pulling the drawer out: the handle observation.
        pulled = (task["obj_init_pos"] + self._link_closed + HANDLE_OBS
                  + jnp.array([0.0, -MAX_DIST, 0.0]))
        return task | {"obj_init_pos": pulled}

    def init_qpos(self, qpos, task):
        return qpos.at[self._qadr_x].set(task["drawer_pos"][0]).at[self._qadr_slide].set(-MAX_DIST)

    def object_obs(self, data, task):
        handle = self.drawer_link_pos(data) + HANDLE_OBS
        return jnp.concatenate([handle, jnp.zeros(4), jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 10 * hamacher(reach(tcp->handle) x gripper closed, in_place), 10 on success."""
        radius = reward_utils.TARGET_RADIUS
        obj, target, obj_init = obs[4:7], task["target_pos"], task["obj_init_pos"]
        tcp = self.tcp_center(data)
        target_to_obj = jnp.linalg.norm(obj - target)
        target_to_obj_init = jnp.linalg.norm(obj_init - target)
        in_place = reward_utils.tolerance(target_to_obj, bounds=(0.0, radius),
                                          margin=jnp.abs(target_to_obj_init - radius),
                                          sigmoid="long_tail")
        tcp_to_obj = jnp.linalg.norm(obj - tcp)
        tcp_to_obj_init = jnp.linalg.norm(obj_init - self.init_tcp)
        reach = reward_utils.tolerance(tcp_to_obj, bounds=(0.0, HANDLE_REACH_RADIUS),
                                       margin=jnp.abs(tcp_to_obj_init - HANDLE_REACH_RADIUS),
                                       sigmoid="gaussian")
        gripper_closed = jnp.clip(action[-1], 0.0, 1.0)
        reach = reward_utils.hamacher_product(reach, gripper_closed)
        success = target_to_obj <= radius + 0.015
        reward = 10.0 * jnp.where(success, 1.0, reward_utils.hamacher_product(reach, in_place))
        return reward, task_metrics(
            reward, success=success, near_object=tcp_to_obj <= 0.01, grasp_success=1.0,
            grasp_reward=reach, in_place_reward=in_place, obj_to_target=target_to_obj)
