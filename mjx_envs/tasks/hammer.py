"""hammer: pick up the hammer and drive the nail into the block
(metaworld/envs/sawyer_hammer_v3.py).

Deviation from the other tasks: the gripper. Meta-World's scripted policy approaches with grab
effort 0 and starts closing (0.8) with its pads still ~3 cm above the handle, which works with
the Sawyer's force-driven, slow fingers (effort 0 open, ~400 N per unit effort, ~10 steps to
close) but not with the robot-wide Panda mapping (effort 0 half closed at the handle's 4 cm,
closed within a step, 40 N at most: the pads land on the handle and the hammer slides and
pitches out of them). So hammer alone drives its fingers Meta-World's way (`_gripper_ctrl`,
hammer.xml's `grip_*` actuators): the position actuators hold the fingers open and two extra
actuators squeeze with ~200 N per unit of effort > 0 on the handle, through a 0.2 s lag.
Sizes, masses and contacts are Meta-World's.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils
from mjx_envs.base import FrankaTaskEnv, TaskSpec, force_grip_ctrl, task_metrics
from mjx_envs.tasks.caging import gripper_caging_reward

HANDLE_LENGTH = 0.14
HEAD_FROM_HAMMER = np.array([0.16, 0.06, 0.0], np.float32)
# The hammer at rest on the table: rocked back on its head onto the handle's end, as in
# Meta-World after its reset pop (origin 2.84 cm up, pitched -3.4 degrees).
REST_Z = 0.0284
REST_QUAT = np.array([0.99955769, 0.0, -0.02973660, 0.0], np.float32)


class Hammer(FrankaTaskEnv):
    spec = TaskSpec(name="hammer", xml="hammer.xml", hand_init=(0.0, 0.4, 0.2),
                    hand_low=(-0.5, 0.40, 0.05), hand_high=(0.5, 1.0, 0.5),
                    obj_low=(-0.1, 0.4, 0.0), obj_high=(0.1, 0.5, 0.0), max_contacts=48)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_hammer = self.qpos_adr("hammer_free")
        self._qadr_nail = self.qpos_adr("NailSlideJoint")
        self._hammer = m.body("hammer").id
        self._nail = m.body("nail_link").id
        box = m.body("box").pos
        self._goal = (box + m.site("goal").pos).astype(np.float32)

    def _gripper_ctrl(self, close: jax.Array) -> jax.Array:
        """Meta-World-like force grip (see the module docstring): the Panda's position actuators
        stay at the open end of the travel, the lagged `grip_*` actuators get the effort (their
        activation is held in [0, 1], so effort <= 0 means open)."""
        return force_grip_ctrl(self, close)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        hammer = self.uniform_object_draw(key)
        return {"obj_init_pos": hammer, "target_pos": jnp.asarray(self._goal)}

    def init_qpos(self, qpos, task):
        pos = task["obj_init_pos"] + jnp.array([0.0, 0.0, REST_Z])
        a = self._qadr_hammer
        return (qpos.at[a:a + 3].set(pos).at[a + 3:a + 7].set(jnp.asarray(REST_QUAT))
                .at[self._qadr_nail].set(0.0))

    def object_obs(self, data, task):
        return jnp.concatenate([data.xpos[self._hammer], data.xquat[self._hammer],
                                data.xpos[self._nail], data.xquat[self._nail]])

    def goal_pos(self, task):
        return task["target_pos"]

    def evaluate_state(self, data, obs, action, task):
        """v2 reward: (2 * grab + 6 * head at the nail) * upright; 10 on success if > 5."""
        hand, hammer = obs[:3], obs[4:7]
        head = hammer + HEAD_FROM_HAMMER
        # grasp anywhere along the handle: its x snaps to the hand's when within half its length
        threshed = hammer.at[0].set(jnp.where(jnp.abs(hammer[0] - hand[0]) < HANDLE_LENGTH / 2,
                                              hand[0], hammer[0]))
        upright = jnp.maximum(1.0 - jnp.linalg.norm(obs[7:11] - jnp.array([1.0, 0, 0, 0])) / 0.4,
                              0.0)
        grab = gripper_caging_reward(self, data, action, threshed, task["obj_init_pos"],
                                     obj_radius=0.015, pad_success_thresh=0.02,
                                     object_reach_radius=0.01, xz_thresh=0.01,
                                     high_density=True)
        in_place = 0.1 * (head[2] > 0.02) + 0.9 * reward_utils.tolerance(
            jnp.linalg.norm(task["target_pos"] - head), bounds=(0.0, 0.02), margin=0.2,
            sigmoid="long_tail")
        reward = (2.0 * grab + 6.0 * in_place) * upright
        nail = data.qpos[self._qadr_nail]
        success = nail > 0.09
        reward = jnp.where(success & (reward > 5.0), 10.0, reward)
        return reward, task_metrics(
            reward, success=success, near_object=upright, grasp_success=grab >= 0.5,
            grasp_reward=grab, in_place_reward=in_place, obj_to_target=0.1 - nail)  # Meta-World reports 0 here

