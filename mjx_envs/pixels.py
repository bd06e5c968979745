"""84x84 RGB observations from MJX's batch renderer (Warp backend; runs on GPU and CPU).

A Warp render context is built for a fixed number of worlds. `Renderer(env, num_worlds=1)`
renders one env (what `mjx_envs.make(..., obs="pixels")` uses); `make_vec` builds one for its
whole batch. Feeding a batch of another size raises a ValueError before anything is compiled.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_envs.base import FrankaTaskEnv

IMAGE_SIZE = 84
PIXEL_CAMERA = "corner"


class Renderer:
    """Renders one camera of a Warp-backed env as uint8 (H, W, 3) images."""

    def __init__(self, env: FrankaTaskEnv, num_worlds: int, *, camera: str = PIXEL_CAMERA,
                 size: int = IMAGE_SIZE):
        if env.impl != "warp":
            raise ValueError("pixel observations need impl='warp' (only MJX's Warp backend "
                             f"renders); got impl={env.impl!r}")
        m = env.mj_model
        try:
            cam_id = m.camera(camera).id
        except KeyError:
            raise ValueError(f"unknown camera {camera!r}; the scene has "
                             f"{[m.camera(i).name for i in range(m.ncam)]}") from None
        self.num_worlds = num_worlds
        self.size = size
        self._mx = env.mx
        # One camera rendered: contexts hold buffers for every camera flagged here.
        self._rc = mjx.create_render_context(
            mjm=m, nworld=num_worlds, cam_res=(size, size), use_textures=False,
            use_shadows=False, render_rgb=[i == cam_id for i in range(m.ncam)],
            render_depth=[False] * m.ncam, enabled_geom_groups=[0, 1, 2])
        from mujoco.mjx.warp import render_context  # only importable with Warp installed

        self._rgb_adr = int(render_context.get(self._rc.pytree()).rgb_adr.numpy()[cam_id])

    def render_batch(self, data: mjx.Data) -> jax.Array:
        """data batched over exactly `num_worlds` worlds -> uint8 [num_worlds, H, W, 3]."""
        batch = data.qpos.shape[0] if data.qpos.ndim == 2 else None
        if batch != self.num_worlds:
            raise ValueError(
                f"this renderer was made for {self.num_worlds} worlds but got a batch of "
                f"{batch if batch is not None else 'one unbatched'} env(s); make a renderer "
                "(or use mjx_envs.make_vec) with num_envs equal to the batch")
        rc = self._rc.pytree()

        def one(d):
            d = mjx.refit_bvh(self._mx, d, rc)
            packed, _, _ = mjx.render(self._mx, d, rc)
            return packed

        packed = jax.vmap(one)(data)
        return self._unpack(packed)

    def render_one(self, data: mjx.Data) -> jax.Array:
        """One unbatched world -> uint8 [H, W, 3]. Needs num_worlds == 1; refuses vmap."""
        if self.num_worlds != 1:
            raise ValueError("render_one needs a renderer made for 1 world")
        return _render_single(self, data)

    def _unpack(self, packed: jax.Array) -> jax.Array:
        n = self.size * self.size
        packed = packed[..., self._rgb_adr:self._rgb_adr + n]
        rgb = jnp.stack([(packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF], axis=-1)
        return rgb.astype(jnp.uint8).reshape(packed.shape[:-1] + (self.size, self.size, 3))


def _single(renderer: Renderer, data: mjx.Data) -> jax.Array:
    # unbatched MJX-Warp calls run as one world
    rc = renderer._rc.pytree()  # noqa: SLF001
    d = mjx.refit_bvh(renderer._mx, data, rc)  # noqa: SLF001
    packed, _, _ = mjx.render(renderer._mx, d, rc)  # noqa: SLF001
    return renderer._unpack(packed)[0]  # noqa: SLF001


def _render_single(renderer: Renderer, data: mjx.Data) -> jax.Array:
    """Renders one world; a vmap over it would silently mismatch the 1-world context."""

    @jax.custom_batching.custom_vmap
    def f(d):
        return _single(renderer, d)

    @f.def_vmap
    def _(axis_size, in_batched, d):
        raise ValueError(
            f"a pixel env from mjx_envs.make() renders exactly one world, but it was vmapped "
            f"over {axis_size}; batched pixel envs come through make_vec")

    return f(data)


class PixelEnv:
    """One env with 84x84 RGB observations (uint8 [84, 84, 3]); the 39-float state stays in
    `info["state_obs"]`. Renders exactly one world: vmapping it raises (use make_vec)."""

    def __init__(self, env: FrankaTaskEnv):
        self.env = env
        self.renderer = Renderer(env, num_worlds=1)

    def __getattr__(self, name):
        return getattr(self.env, name)

    @property
    def observation_shape(self) -> tuple[int, int, int]:
        return (self.renderer.size, self.renderer.size, 3)

    def reset(self, key):
        s = self.env.reset(key)
        return s.replace(obs=self.renderer.render_one(s.data), info=s.info | {"state_obs": s.obs})

    def step(self, state, action):
        inner = state.replace(obs=state.info["state_obs"],
                              info={k: v for k, v in state.info.items() if k != "state_obs"})
        s = self.env.step(inner, action)
        return s.replace(obs=self.renderer.render_one(s.data), info=s.info | {"state_obs": s.obs})
