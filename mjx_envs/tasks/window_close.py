"""window-close: slide the open window shut by pushing its handle
(metaworld/envs/sawyer_window_close_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics

OPEN = 0.2  # the sash starts slid fully open
HANDLE_RADIUS = 0.02


class WindowClose(FrankaTaskEnv):
    spec = TaskSpec(name="window-close", xml="window_close.xml", hand_init=(0.0, 0.4, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(0.0, 0.75, 0.2), obj_high=(0.0, 0.9, 0.2), max_contacts=24)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_y = self.qpos_adr("window_y")
        self._qadr_slide = self.qpos_adr("window_slide")
        self._handle = m.site("handleCloseStart").id
        self._window0 = m.body("window").pos.astype(np.float32)
        # handle site relative to the window origin with the sash closed
        self._handle_closed = (m.body("windowb_a").pos + m.site("handleCloseStart").pos).astype(
            np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        window = self.uniform_object_draw(key)
        # Meta-World: the target is the window's own position; the handle starts OPEN along x.
        handle_init = window + self._handle_closed + jnp.array([OPEN, 0.0, 0.0])
        return {"obj_init_pos": window, "target_pos": window, "handle_init": handle_init}

    def init_qpos(self, qpos, task):
        off = task["obj_init_pos"] - self._window0
        return qpos.at[self._qadr_y].set(off[1]).at[self._qadr_slide].set(OPEN)

    def object_obs(self, data, task):
        return jnp.concatenate([data.site_xpos[self._handle], jnp.zeros(4), jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 10 * hamacher(reach(tcp->handle), in_place(handle x -> target x))."""
        radius = reward_utils.TARGET_RADIUS
        obj, target, handle_init = obs[4:7], task["target_pos"], task["handle_init"]
        tcp = self.tcp_center(data)
        target_to_obj = jnp.abs(obj[0] - target[0])
        target_to_obj_init = jnp.abs(handle_init[0] - target[0])
        in_place = reward_utils.tolerance(target_to_obj, bounds=(0.0, radius),
                                          margin=jnp.abs(target_to_obj_init - radius),
                                          sigmoid="long_tail")
        tcp_to_obj = jnp.linalg.norm(obj - tcp)
        tcp_to_obj_init = jnp.linalg.norm(handle_init - self.init_tcp)
        reach = reward_utils.tolerance(tcp_to_obj, bounds=(0.0, HANDLE_RADIUS),
                                       margin=jnp.abs(tcp_to_obj_init - HANDLE_RADIUS),
                                       sigmoid="gaussian")
        reward = 10.0 * reward_utils.hamacher_product(reach, in_place)
        return reward, task_metrics(
            reward, success=target_to_obj <= radius, near_object=tcp_to_obj <= 0.05,
            grasp_success=1.0, grasp_reward=reach, in_place_reward=in_place,
            obj_to_target=target_to_obj)
