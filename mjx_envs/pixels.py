"""84x84 RGB observations from MJX's batch renderer (Warp; runs on GPU and CPU).

Envs on the Warp backend are rendered from their own data; envs on MuJoCo's C engine
(`impl="cpu"`) from a Warp data that takes the poses the C engine computed (geoms, cameras,
lights), so the frames are Warp's either way. A Warp render context is built for a fixed
number of worlds. `Renderer(env, num_worlds=1)`
renders one env (what `mjx_envs.make(..., obs="pixels")` uses); `make_vec` builds one for its
whole batch. Feeding a batch of another size raises a ValueError before anything is compiled.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_envs.base import FrankaTaskEnv

IMAGE_SIZE = 84
RENDER_IMPLS = ("warp", "cpu")
PIXEL_CAMERA = "corner"


class Renderer:
    """Renders one camera of a Warp-backed env as uint8 (H, W, 3) images."""

    def __init__(self, env: FrankaTaskEnv, num_worlds: int, *, camera: str = PIXEL_CAMERA,
                 size: int = IMAGE_SIZE):
        if env.impl not in RENDER_IMPLS:
            raise ValueError(f"pixel observations need impl in {RENDER_IMPLS} (MJX's JAX "
                             f"backend cannot render); got impl={env.impl!r}")
        m = env.mj_model
        try:
            cam_id = m.camera(camera).id
        except KeyError:
            raise ValueError(f"unknown camera {camera!r}; the scene has "
                             f"{[m.camera(i).name for i in range(m.ncam)]}") from None
        self.num_worlds = num_worlds
        self.size = size
        if env.impl == "warp":
            self._mx, self._pose_data = env.mx, None
        else:  # C-engine poses into a Warp data, per world
            self._mx = mjx.put_model(m, impl="warp")
            self._pose_data = mjx.make_data(m, impl="warp", naconmax=1, njmax=1)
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
            d = self.warp_data(d)
            d = mjx.refit_bvh(self._mx, d, rc)
            packed, _, _ = mjx.render(self._mx, d, rc)
            return packed

        packed = jax.vmap(one)(data)
        return self._unpack(packed)

    def warp_data(self, data) -> mjx.Data:
        """The Warp data to render: the env's own, or one holding a C-engine state's poses."""
        if self._pose_data is None:
            return data
        c = data
        d = self._pose_data.replace(
            qpos=c.qpos, geom_xpos=c.geom_xpos, geom_xmat=c.geom_xmat.reshape(-1, 3, 3),
            cam_xpos=c.cam_xpos, cam_xmat=c.cam_xmat.reshape(-1, 3, 3))
        return d.tree_replace({"_impl.light_xpos": c.light_xpos,
                               "_impl.light_xdir": c.light_xdir})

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
    d = mjx.refit_bvh(renderer._mx, renderer.warp_data(data), rc)  # noqa: SLF001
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
