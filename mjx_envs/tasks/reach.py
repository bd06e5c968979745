"""reach: bring the fingertips to a goal in the air; the puck is only an observed bystander
(metaworld/envs/sawyer_reach_v3.py)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.puck import PuckTask


class Reach(PuckTask):
    # obj_low/high: Meta-World's rand_vec box, puck (x, y, z) then goal (x, y, z)
    spec = TaskSpec(name="reach", xml="puck.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.6, 0.02, -0.1, 0.8, 0.05),
                    obj_high=(0.1, 0.7, 0.02, 0.1, 0.9, 0.3), max_contacts=24)

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 10 * in_place(tcp -> goal), margin from the hand's start (not the tcp)."""
        radius = reward_utils.TARGET_RADIUS
        target = task["target_pos"]
        tcp_to_target = jnp.linalg.norm(self.tcp_center(data) - target)
        margin = jnp.linalg.norm(jnp.asarray(np.array(self.spec.hand_init), jnp.float32) - target)
        in_place = reward_utils.tolerance(tcp_to_target, bounds=(0.0, radius), margin=margin,
                                          sigmoid="long_tail")
        reward = 10.0 * in_place
        # Meta-World reports the distance itself as near_object and grasp_reward
        return reward, task_metrics(
            reward, success=tcp_to_target <= radius, near_object=tcp_to_target,
            grasp_success=1.0, grasp_reward=tcp_to_target, in_place_reward=in_place,
            obj_to_target=tcp_to_target)
