"""door-unlock: turn the safe's lock bar from down (locked) to level
(metaworld/envs/sawyer_door_unlock_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics

LOCKED = 1.5708
TARGET_FROM_LOCK = np.array([0.1, -0.04, 0.0], np.float32)
LOCK_LENGTH = 0.1
SHOULDER_OFFSET = np.array([0.0, 0.055, 0.07], np.float32)
SHOULDER_SCALE = np.array([0.25, 1.0, 0.5], np.float32)


class DoorUnlock(FrankaTaskEnv):
    spec = TaskSpec(name="door-unlock", xml="door_unlock.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, -0.15), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.8, 0.15), obj_high=(0.1, 0.85, 0.15), max_contacts=24)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_x = self.qpos_adr("door_x")
        self._qadr_y = self.qpos_adr("door_y")
        self._qadr_lock = self.qpos_adr("lock_joint")
        self._site = m.site("lockStartUnlock").id
        self._door_link = m.body("door_link").id
        self._door0 = m.body("door").pos.astype(np.float32)
        # lock_link's origin (on the hinge) relative to the door body
        self._lock_from_door = (m.body("door_link").pos + m.body("lock_link").pos).astype(
            np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        door = self.uniform_object_draw(key)
        lock = door + self._lock_from_door  # Meta-World's obj_init_pos: lock_link's position
        return {"obj_init_pos": door, "lock_pos": lock, "target_pos": lock + TARGET_FROM_LOCK}

    def init_qpos(self, qpos, task):
        off = task["obj_init_pos"] - self._door0
        return (qpos.at[self._qadr_x].set(off[0]).at[self._qadr_y].set(off[1])
                .at[self._qadr_lock].set(LOCKED))

    def object_obs(self, data, task):
        return jnp.concatenate([data.site_xpos[self._site], data.xquat[self._door_link],
                                jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 2 * ready to push (hand's shoulder near the lock) + 8 * pushed."""
        gripper, lock = obs[:3], obs[4:7]
        scale = jnp.asarray(SHOULDER_SCALE)
        shoulder_to_lock = jnp.linalg.norm((gripper + SHOULDER_OFFSET - lock) * scale)
        shoulder_to_lock_init = jnp.linalg.norm(
            (self.init_tcp + SHOULDER_OFFSET - task["lock_pos"]) * scale)
        ready = reward_utils.tolerance(shoulder_to_lock, bounds=(0.0, 0.02),
                                       margin=shoulder_to_lock_init, sigmoid="long_tail")
        obj_to_target = jnp.abs(task["target_pos"][0] - lock[0])
        pushed = reward_utils.tolerance(obj_to_target, bounds=(0.0, 0.005), margin=LOCK_LENGTH,
                                        sigmoid="long_tail")
        reward = 2.0 * ready + 8.0 * pushed
        return reward, task_metrics(
            reward, success=obj_to_target <= 0.02, near_object=shoulder_to_lock <= 0.05,
            grasp_success=obs[3] > 0, grasp_reward=ready, in_place_reward=pushed,
            obj_to_target=obj_to_target)
