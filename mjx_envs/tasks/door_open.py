"""door-open: pull the safe's door open by its handle (metaworld/envs/sawyer_door_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics

TARGET_FROM_DOOR = np.array([-0.3, -0.45, 0.0], np.float32)


def quat_mul(a: jax.Array, b: jax.Array) -> jax.Array:
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, ax, ay, az = a[0], a[1], a[2], a[3]
    bw, bx, by, bz = b[0], b[1], b[2], b[3]
    return jnp.stack([aw * bw - ax * bx - ay * by - az * bz,
                      aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw])


def scipy_quat(wxyz: jax.Array) -> jax.Array:
    """(x, y, z, w) with w >= 0: what Meta-World's `Rotation.from_matrix(...).as_quat()` gives."""
    q = jnp.where(wxyz[0] < 0, -wxyz, wxyz)
    return jnp.concatenate([q[1:], q[:1]])


class DoorOpen(FrankaTaskEnv):
    spec = TaskSpec(name="door-open", xml="door_open.xml", hand_init=(0.0, 0.6, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(0.0, 0.85, 0.15), obj_high=(0.1, 0.95, 0.15), max_contacts=36)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_x = self.qpos_adr("door_x")
        self._qadr_y = self.qpos_adr("door_y")
        self._qadr_door = self.qpos_adr("doorjoint")
        self._link = m.body("door_link").id
        self._handle = m.geom("handle").id
        self._handle_quat = m.geom_quat[self._handle].astype(np.float32)
        self._door0 = m.body("door").pos.astype(np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        door = self.uniform_object_draw(key)
        return {"obj_init_pos": door, "target_pos": door + TARGET_FROM_DOOR}

    def init_qpos(self, qpos, task):
        off = task["obj_init_pos"] - self._door0
        return (qpos.at[self._qadr_x].set(off[0]).at[self._qadr_y].set(off[1])
                .at[self._qadr_door].set(0.0))

    def handle_obs(self, data) -> jax.Array:
        quat = quat_mul(data.xquat[self._link], jnp.asarray(self._handle_quat))
        return jnp.concatenate([data.geom_xpos[self._handle], scipy_quat(quat)])

    def object_obs(self, data, task):
        return jnp.concatenate([self.handle_obs(data), jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 2 * hamacher(ready to open, grab effort) + 8 * opened; 10 on success."""
        theta = data.qpos[self._qadr_door]
        grab = (jnp.clip(action[3], -1.0, 1.0) + 1.0) / 2.0
        hand, door = obs[:3], obs[4:7] + jnp.array([-0.05, 0.0, 0.0])
        threshold = 0.12
        # a funnel-shaped floor around the handle keeps the hand from running into it early
        radius = jnp.linalg.norm(hand[:2] - door[:2])
        floor = jnp.where(radius <= threshold, 0.0,
                          0.04 * jnp.log(jnp.maximum(radius - threshold, 1e-12)) + 0.4)
        above_floor = jnp.where(
            hand[2] >= floor, 1.0,
            reward_utils.tolerance(floor - hand[2], bounds=(0.0, 0.01),
                                   margin=jnp.maximum(floor / 2.0, 0.0), sigmoid="long_tail"))
        in_place = reward_utils.tolerance(
            jnp.linalg.norm(hand - door - jnp.array([0.05, 0.03, -0.01])),
            bounds=(0.0, threshold / 2.0), margin=0.5, sigmoid="long_tail")
        ready = reward_utils.hamacher_product(above_floor, in_place)
        opened = 0.2 * (theta < -np.pi / 90.0) + 0.8 * reward_utils.tolerance(
            np.pi / 2.0 + np.pi / 6.0 + theta, bounds=(0.0, 0.5), margin=np.pi / 3.0,
            sigmoid="long_tail")
        handle_to_target = jnp.abs(obs[4] - task["target_pos"][0])
        success = handle_to_target <= 0.08
        reward = 2.0 * reward_utils.hamacher_product(ready, grab) + 8.0 * opened
        reward = jnp.where(success, 10.0, reward)
        # obj_to_target: Meta-World reports 0 here; the distance is more useful
        return reward, task_metrics(
            reward, success=success, near_object=ready, grasp_success=grab >= 0.5,
            grasp_reward=grab, in_place_reward=opened, obj_to_target=handle_to_target)
