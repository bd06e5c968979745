"""button-press-topdown: press the button box's button down from above
(metaworld/envs/sawyer_button_press_topdown_v3.py)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, task_metrics

# Meta-World observes the button body's origin raised 19.3 cm: the top of its cap.
BUTTON_FROM_BODY = np.array([0.0, 0.0, 0.193], np.float32)


class ButtonPressTopdown(FrankaTaskEnv):
    spec = TaskSpec(name="button-press-topdown", xml="button_press_topdown.xml",
                    hand_init=(0.0, 0.4, 0.2), hand_low=(-0.5, 0.40, 0.05),
                    hand_high=(0.5, 1.0, 0.5), obj_low=(-0.1, 0.8, 0.115),
                    obj_high=(0.1, 0.9, 0.115), max_contacts=40)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_x = self.qpos_adr("box_x")
        self._qadr_y = self.qpos_adr("box_y")
        self._qadr_btn = self.qpos_adr("btnbox_joint")
        self._button = m.body("button").id
        self._base0 = m.body("button_base").pos.astype(np.float32)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        # sites relative to the box origin (Meta-World reads them after moving the box)
        self._hole = (d.site("hole").xpos - self._base0).astype(np.float32)
        start = d.site("buttonStart").xpos - self._base0
        self._obj_to_target_init = float(abs(self._hole[2] - start[2]))

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        box = self.uniform_object_draw(key)
        return {"obj_init_pos": box, "target_pos": box + self._hole}

    def init_qpos(self, qpos, task):
        off = task["obj_init_pos"] - self._base0
        return (qpos.at[self._qadr_x].set(off[0]).at[self._qadr_y].set(off[1])
                .at[self._qadr_btn].set(0.0))

    def object_obs(self, data, task):
        button = data.xpos[self._button] + BUTTON_FROM_BODY
        return jnp.concatenate([button, data.xquat[self._button], jnp.zeros(7)])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: 5 * hamacher(gripper closed, near button) + 5 * pressed (once within 3 cm)."""
        obj, target = obs[4:7], task["target_pos"]
        tcp = self.tcp_center(data)
        tcp_to_obj = jnp.linalg.norm(obj - tcp)
        tcp_to_obj_init = jnp.linalg.norm(obj - self.init_tcp)  # sic: Meta-World's current obj
        obj_to_target = jnp.abs(target[2] - obj[2])
        tcp_closed = 1.0 - obs[3]
        near_button = reward_utils.tolerance(tcp_to_obj, bounds=(0.0, 0.01),
                                             margin=tcp_to_obj_init, sigmoid="long_tail")
        pressed = reward_utils.tolerance(obj_to_target, bounds=(0.0, 0.005),
                                         margin=self._obj_to_target_init, sigmoid="long_tail")
        reward = 5.0 * reward_utils.hamacher_product(tcp_closed, near_button)
        reward = reward + jnp.where(tcp_to_obj <= 0.03, 5.0 * pressed, 0.0)
        return reward, task_metrics(
            reward, success=obj_to_target <= 0.024, near_object=tcp_to_obj <= 0.05,
            grasp_success=obs[3] > 0, grasp_reward=near_button, in_place_reward=pressed,
            obj_to_target=obj_to_target)
