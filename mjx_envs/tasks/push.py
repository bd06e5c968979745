"""push: slide the puck over the table to a goal on it (metaworld/envs/sawyer_push_v3.py).

Gripper (puck.PuckTask): Sawyer-like force-driven fingers, armature 20, damping 300, kp 300
instead of the Sawyer's 100 / 1000 / 400. Meta-World's policy closes (effort 0.6) from 10 cm
above the puck and heads for the goal as soon as the hand is 4 cm over it, closed or not: the
Sawyer's timing closes after the hand has moved off and our 1.8 cm pads (the Sawyer's: 3 cm)
lose the puck (10 resets: 0.6), faster fingers land on top of it (10, 200, 400: 0.2).

Pads: the Sawyer's width, 3 cm (`pad_half_width`). With the Panda's 1.8 cm the puck, gripped
off-centre while pushed, hit the table (200-260 N contact peaks) and crept sideways out of the
grip: 0.94 / 0.90 with N(0, 0.1) over 50 resets; stiffer pad contacts (pad_contact 0.99-0.999)
made it worse (0.80). With 3 cm pads: 1.00 / 1.00 (cpu, 50 resets, seeds 1 and 2; the Sawyer:
1.00 / 1.00). C-engine contact peak 11 (noisy expert; max_contacts 24).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from mjx_envs import reward_utils
from mjx_envs.base import TaskSpec, task_metrics
from mjx_envs.tasks.caging import gripper_caging_reward
from mjx_envs.tasks.puck import REST_Z, PuckTask


class Push(PuckTask):
    grip = (20.0, 300.0, 300.0)  # finger armature, damping, kp: see the module docstring
    pad_half_width = 0.015  # the Sawyer's pads (see the module docstring)
    # obj_low/high: Meta-World's rand_vec box, puck (x, y, z) then goal (x, y, z)
    spec = TaskSpec(name="push", xml="puck.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.6, 0.02, -0.1, 0.8, 0.01),
                    obj_high=(0.1, 0.7, 0.02, 0.1, 0.9, 0.02), max_contacts=24)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        # Meta-World keeps the drawn xy of both and puts them at the resting puck's height
        task = super().sample_task(key)
        return task | {"obj_init_pos": task["obj_init_pos"].at[2].set(REST_Z),
                       "target_pos": task["target_pos"].at[2].set(REST_Z)}

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 2 * caging grasp; + 1 + (that again) + 5 * in_place with the fingertips
        on the puck and the gripper not shut; 10 within TARGET_RADIUS of the goal."""
        radius = reward_utils.TARGET_RADIUS
        obj, tcp_opened = obs[4:7], obs[3]
        target, obj_init = task["target_pos"], task["obj_init_pos"]
        tcp_to_obj = jnp.linalg.norm(obj - self.tcp_center(data))
        target_to_obj = jnp.linalg.norm(obj - target)
        in_place = reward_utils.tolerance(target_to_obj, bounds=(0.0, radius),
                                          margin=jnp.linalg.norm(obj_init - target),
                                          sigmoid="long_tail")
        grasped = gripper_caging_reward(self, data, action, obj, obj_init, obj_radius=0.015,
                                        pad_success_thresh=0.05, object_reach_radius=0.01,
                                        xz_thresh=0.005, high_density=True)
        reward = 2.0 * grasped
        reward = jnp.where((tcp_to_obj < 0.02) & (tcp_opened > 0),
                           reward + 1.0 + reward + 5.0 * in_place, reward)
        reward = jnp.where(target_to_obj < radius, 10.0, reward)
        grasp_success = self.touching(data, obj) & (tcp_opened > 0) & (obj[2] - 0.02 > obj_init[2])
        return reward, task_metrics(
            reward, success=target_to_obj <= radius, near_object=tcp_to_obj <= 0.03,
            grasp_success=grasp_success, grasp_reward=grasped, in_place_reward=in_place,
            obj_to_target=target_to_obj)
