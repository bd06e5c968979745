"""Shared pieces of the two drawer tasks: the drawer scene and its handle geometry."""

from __future__ import annotations

import jax
import mujoco
import numpy as np

from mjx_envs.base import FrankaTaskEnv

# Meta-World: the handle observation is the drawer link's frame origin (gymnasium's
# `get_body_com` returns xpos) shifted 16 cm towards the robot.
HANDLE_FROM_COM = np.array([0.0, -0.16, 0.0], np.float32)


class DrawerEnv(FrankaTaskEnv):
    """Drawer on heavy fixture joints: `drawer_x` places it, `drawer_slide` opens it (-0.16..0)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        m = self.mj_model
        self._qadr_x = self.qpos_adr("drawer_x")
        self._qadr_slide = self.qpos_adr("drawer_slide")
        self._link = m.body("drawer_link").id
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        # The closed drawer link's origin relative to the drawer body.
        self._link_closed = (d.xpos[self._link] - m.body("drawer").pos).astype(np.float32)

    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        drawer = self.uniform_object_draw(key)
        return {"drawer_pos": drawer, "obj_init_pos": drawer,
                "target_pos": drawer + self.target_offset}

    def drawer_link_pos(self, data) -> jax.Array:
        return data.xpos[self._link]
