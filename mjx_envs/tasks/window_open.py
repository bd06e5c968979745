"""window-open: slide the shut window open by pushing its handle along +x
(metaworld/envs/sawyer_window_open_v3.py). Shares window-close's window (assets/window_*.xml)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics

TRAVEL = 0.2  # Meta-World's target: the window's position + 0.2 along x
HANDLE_RADIUS = 0.02


class WindowOpen(FrankaTaskEnv):
    spec = TaskSpec(name="window-open", xml="window_open.xml", hand_init=(0.0, 0.4, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.7, 0.16), obj_high=(0.1, 0.9, 0.16), max_contacts=24)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_x = self.qpos_adr("window_x")
        self._qadr_y = self.qpos_adr("window_y")
        self._handle = m.site("handleOpenStart").id
        self._window0 = m.body("window").pos.astype(np.float32)
        # handle site relative to the window origin with the sash shut (slide 0)
        self._handle_shut = (m.body("windowb_a").pos + m.site("handleOpenStart").pos).astype(
            np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        window = self.uniform_object_draw(key)
        # Meta-World reads its handle_init from site positions not yet recomputed for the new
        # window (the previous episode's); we use the handle where this reset puts it, as
        # window-close does.
        return {"obj_init_pos": window, "target_pos": window + jnp.array([TRAVEL, 0.0, 0.0]),
                "handle_init": window + self._handle_shut}

    def init_qpos(self, qpos, task):
        off = task["obj_init_pos"] - self._window0
        return qpos.at[self._qadr_x].set(off[0]).at[self._qadr_y].set(off[1])

    def object_obs(self, data, task):
        return jnp.concatenate([data.site_xpos[self._handle], jnp.zeros(4), jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 10 * hamacher(reach(tcp->handle), in_place(handle x -> target x)); unlike
        window-close, the in-place margin starts from the window (not the handle) and the reach
        term is long-tailed."""
        radius = reward_utils.TARGET_RADIUS
        obj, target = obs[4:7], task["target_pos"]
        tcp = self.tcp_center(data)
        target_to_obj = jnp.abs(obj[0] - target[0])
        target_to_obj_init = jnp.abs(task["obj_init_pos"][0] - target[0])
        in_place = reward_utils.tolerance(target_to_obj, bounds=(0.0, radius),
                                          margin=jnp.abs(target_to_obj_init - radius),
                                          sigmoid="long_tail")
        tcp_to_obj = jnp.linalg.norm(obj - tcp)
        tcp_to_obj_init = jnp.linalg.norm(task["handle_init"] - self.init_tcp)
        reach = reward_utils.tolerance(tcp_to_obj, bounds=(0.0, HANDLE_RADIUS),
                                       margin=jnp.abs(tcp_to_obj_init - HANDLE_RADIUS),
                                       sigmoid="long_tail")
        reward = 10.0 * reward_utils.hamacher_product(reach, in_place)
        return reward, task_metrics(
            reward, success=target_to_obj <= radius, near_object=tcp_to_obj <= 0.05,
            grasp_success=1.0, grasp_reward=reach, in_place_reward=in_place,
            obj_to_target=target_to_obj)
