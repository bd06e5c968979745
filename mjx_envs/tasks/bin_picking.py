"""bin-picking: pick the cube out of the red bin and drop it in the blue one
(metaworld/envs/sawyer_bin_picking_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics
from mjx_envs.tasks.caging import gripper_caging_reward

# The cube's centre resting on the start bin's 1 cm floor (Meta-World's obj_init_pos z is the
# cube's height before the reset, which is this once it has settled).
REST_Z = 0.03
# Meta-World's hand floor is z = 0.07. Its scripted policy lifts once |hand z - (cube z + 0.03)|
# <= 0.01, which with the cube on the bin floor (0.03) is exactly 0.07: the Sawyer's wobbling
# hand crosses it now and then, the Franka's stiff one sits on it and float rounding decides.
# One millimetre lower keeps the test decided.
HAND_FLOOR = 0.069


class BinPicking(FrankaTaskEnv):
    spec = TaskSpec(name="bin-picking", xml="bin_picking.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, HAND_FLOOR), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.21, 0.65, 0.02), obj_high=(-0.03, 0.75, 0.02),
                    max_contacts=64)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_obj = self.qpos_adr("obj_free")
        self._obj = m.body("obj").id
        self._goal = m.body("bin_goal").pos.astype(np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        draw = self.uniform_object_draw(key)
        obj = draw.at[2].set(REST_Z)
        target = jnp.asarray(self._goal)
        return {"rand_vec": draw, "obj_init_pos": obj, "target_pos": target,
                "target_to_obj_init": jnp.linalg.norm(obj - target)}

    def init_qpos(self, qpos, task):
        a = self._qadr_obj
        return (qpos.at[a:a + 3].set(task["obj_init_pos"])
                .at[a + 3:a + 7].set(jnp.array([1.0, 0.0, 0.0, 0.0])))

    def object_obs(self, data, task):
        return jnp.concatenate([data.xpos[self._obj], data.xquat[self._obj], jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: hamacher(caging grasp, in place), + 1 + 5 * hamacher(above the funnel floors,
        in place) once grasped and lifted; 10 within TARGET_RADIUS of the goal bin."""
        radius = reward_utils.TARGET_RADIUS
        hand, obj = obs[:3], obs[4:7]
        target, obj_init = task["target_pos"], task["obj_init_pos"]
        target_to_obj = jnp.linalg.norm(obj - target)
        in_place = reward_utils.tolerance(target_to_obj, bounds=(0.0, radius),
                                          margin=task["target_to_obj_init"],
                                          sigmoid="long_tail")
        threshold = 0.03
        radii = jnp.stack([jnp.linalg.norm(hand[:2] - obj_init[:2]),
                           jnp.linalg.norm(hand[:2] - target[:2])])
        # a pair of funnels around the start and goal positions keeps the hand off the bin edges
        floors = jnp.where(radii > threshold,
                           0.02 * jnp.log(jnp.maximum(radii - threshold, 1e-12)) + 0.2, 0.0)
        floor = jnp.min(floors)
        above_floor = jnp.where(
            hand[2] >= floor, 1.0,
            reward_utils.tolerance(jnp.maximum(floor - hand[2], 0.0), bounds=(0.0, 0.01),
                                   margin=0.05, sigmoid="long_tail"))
        grasped = gripper_caging_reward(self, data, action, obj, obj_init, obj_radius=0.015,
                                        pad_success_thresh=0.05, object_reach_radius=0.01,
                                        xz_thresh=0.01, desired_gripper_effort=0.7,
                                        high_density=True)
        reward = reward_utils.hamacher_product(grasped, in_place)
        near_object = jnp.linalg.norm(obj - hand) < 0.04
        pinched_without_obj = obs[3] < 0.43
        lifted = obj[2] - 0.02 > obj_init[2]
        grasp_success = near_object & lifted & ~pinched_without_obj
        reward = reward + jnp.where(
            grasp_success, 1.0 + 5.0 * reward_utils.hamacher_product(above_floor, in_place), 0.0)
        success = target_to_obj < radius
        reward = jnp.where(success, 10.0, reward)
        return reward, task_metrics(
            reward, success=target_to_obj <= radius, near_object=near_object,
            grasp_success=grasp_success, grasp_reward=grasped, in_place_reward=in_place,
            obj_to_target=target_to_obj)
