"""84x84 RGB observations from MJX's batch renderer (Warp; runs on GPU and CPU).

Frames are drawn from the poses a state holds (geoms, cameras, lights), copied into a Warp
data: envs on the Warp backend and on MuJoCo's C engine (`impl="cpu"`) render the same way.
A Warp render context is built for a fixed number of worlds: `Renderer(env, num_worlds)`
renders batches of `num_worlds` envs; under a `jax.vmap` over R copies of the batch (runs, as
`fac_jax.make_train(cfg, runs=R)` vmaps them) it renders all R x num_worlds worlds in one call,
from a context of that many worlds built when the vmap is first traced.
`Renderer(env, 1)` renders one env (what `mjx_envs.make(..., obs_type="pixels")` uses). A batch of
another size raises a ValueError before anything is compiled.

Render contexts outlive their renderers: a compiled program names its context by a key and
holds no reference to it, and Warp looks the context up again whenever it re-captures a
render (new buffer addresses, e.g. the first call after a trace). A context whose renderer
is collected goes back to a pool (`_ContextPool`) instead of being freed, so a program that
outlives its env keeps rendering, and a later renderer of the same model and size reuses it.
"""

from __future__ import annotations

import collections
import hashlib
import pickle
import weakref

import jax
import jax.numpy as jnp
from mjx_envs.base import FrankaTaskEnv, mjx, warp_graph_mode

IMAGE_SIZE = 84
RENDER_IMPLS = ("warp", "cpu")
PIXEL_CAMERA = "corner"


def poses(data) -> dict[str, jax.Array]:
    """The fields the renderer reads, from MJX data or a C-engine `CpuData`."""
    impl = getattr(data, "_impl", None)
    light = impl if impl is not None and hasattr(impl, "light_xpos") else data
    lead = data.geom_xpos.shape[:-2]
    return {"geom_xpos": data.geom_xpos,
            "geom_xmat": data.geom_xmat.reshape(lead + (-1, 3, 3)),
            "cam_xpos": data.cam_xpos, "cam_xmat": data.cam_xmat.reshape(lead + (-1, 3, 3)),
            "light_xpos": light.light_xpos, "light_xdir": light.light_xdir}


class _ContextPool:
    """MJX-Warp render contexts by (model, worlds, size, camera): never freed, each held by
    at most one live Renderer, handed to the next Renderer of that spec once its holder is
    collected. Peak memory is the most renderers of one spec alive at once."""

    def __init__(self):
        # deques, no lock: a renderer's finalizer can run inside `take` (a garbage collection
        # there), and deque append / pop are atomic
        self._free: dict[tuple, collections.deque] = {}
        self.created = 0

    def take(self, owner: object, m, nworld: int, size: int, cam_id: int):
        spec = (hashlib.sha1(pickle.dumps(m)).hexdigest(), nworld, size, cam_id)
        free = self._free.setdefault(spec, collections.deque())
        try:
            rc = free.pop()
        except IndexError:
            rc = None
        if rc is None:  # one camera rendered: contexts hold buffers for every camera flagged
            rc = mjx.create_render_context(
                mjm=m, nworld=nworld, cam_res=(size, size), use_textures=False,
                use_shadows=False, render_rgb=[i == cam_id for i in range(m.ncam)],
                render_depth=[False] * m.ncam, enabled_geom_groups=[0, 1, 2])
            self.created += 1
        weakref.finalize(owner, self._give_back, spec, rc)
        return rc

    def _give_back(self, spec, rc):
        self._free[spec].append(rc)


CONTEXTS = _ContextPool()


class Renderer:
    """Renders one camera of an env as uint8 (H, W, 3) images."""

    def __init__(self, env: FrankaTaskEnv, num_worlds: int, *, camera: str = PIXEL_CAMERA,
                 size: int = IMAGE_SIZE):
        if env.impl not in RENDER_IMPLS:
            raise ValueError(f"pixel observations need impl in {RENDER_IMPLS} (MJX's JAX "
                             f"backend cannot render); got impl={env.impl!r}")
        if num_worlds < 1:
            raise ValueError(f"num_worlds must be >= 1, got {num_worlds}")
        m = env.mj_model
        try:
            cam_id = m.camera(camera).id
        except KeyError:
            raise ValueError(f"unknown camera {camera!r}; the scene has "
                             f"{[m.camera(i).name for i in range(m.ncam)]}") from None
        self.num_worlds = num_worlds
        self.size = size
        self._mx = env.physics.mx if env.impl == "warp" else mjx.put_model(
            m, impl="warp", graph_mode=warp_graph_mode("warp"))
        self._pose_data = mjx.make_data(m, impl="warp", naconmax=1, njmax=1)
        self._m, self._cam_id = m, cam_id
        self._contexts: dict[int, tuple] = {}  # worlds -> (render context, rgb address)
        self._context(num_worlds)  # the unbatched batch's: a bad model fails here, not in a trace
        self._runs = self._runs_fn()

    def _context(self, nworld: int) -> tuple:
        """(render context, its rgb buffer's address) for `nworld` worlds, built on first use
        (a vmap over R copies of the batch asks for R x num_worlds while it is traced)."""
        if nworld not in self._contexts:
            from mujoco.mjx.warp import render_context  # only importable with Warp installed

            rc = CONTEXTS.take(self, self._m, nworld, self.size, self._cam_id)
            adr = int(render_context.get(rc.pytree()).rgb_adr.numpy()[self._cam_id])
            self._contexts[nworld] = (rc, adr)
        return self._contexts[nworld]

    def render_batch(self, data) -> jax.Array:
        """data batched over exactly `num_worlds` worlds -> uint8 [num_worlds, H, W, 3]
        (under a vmap over R copies: all R x num_worlds worlds in one render)."""
        batch = data.qpos.shape[0] if data.qpos.ndim == 2 else None
        if batch != self.num_worlds:
            raise ValueError(
                f"this renderer was made for {self.num_worlds} worlds but got a batch of "
                f"{batch if batch is not None else 'one unbatched'} env(s); make a renderer "
                "(or use mjx_envs.make_vec) with num_envs equal to the batch")
        return self._runs(poses(data))

    def _runs_fn(self):
        n = self.num_worlds

        @jax.custom_batching.custom_vmap
        def render(p):
            return self._render_flat(p)

        @render.def_vmap
        def _(axis_size, in_batched, p):  # R copies: their worlds flattened into one render
            batched = in_batched[0]  # one entry per argument: the dict of poses
            p = {k: v if batched[k] else jnp.broadcast_to(v, (axis_size,) + v.shape)
                 for k, v in p.items()}
            flat = {k: v.reshape((axis_size * n,) + v.shape[2:]) for k, v in p.items()}
            img = self._render_flat(flat)
            return img.reshape((axis_size, n) + img.shape[1:]), True

        return render

    def _warp_data(self, p: dict[str, jax.Array]) -> mjx.Data:
        d = self._pose_data.replace(geom_xpos=p["geom_xpos"], geom_xmat=p["geom_xmat"],
                                    cam_xpos=p["cam_xpos"], cam_xmat=p["cam_xmat"])
        return d.tree_replace({"_impl.light_xpos": p["light_xpos"],
                               "_impl.light_xdir": p["light_xdir"]})

    def _render_flat(self, p: dict[str, jax.Array]) -> jax.Array:
        """Poses of W worlds, batched [W] -> uint8 [W, H, W, 3] (a context of W worlds)."""
        rc, adr = self._context(p["geom_xpos"].shape[0])
        rc = rc.pytree()

        def one(q):
            d = self._warp_data(q)
            d = mjx.refit_bvh(self._mx, d, rc)
            packed, _, _ = mjx.render(self._mx, d, rc)
            return packed

        return self._unpack(jax.vmap(one)(p), adr)

    def render_one(self, data) -> jax.Array:
        """One unbatched world -> uint8 [H, W, 3]. Needs num_worlds == 1; refuses vmap."""
        if self.num_worlds != 1:
            raise ValueError("render_one needs a renderer made for 1 world")
        return _render_single(self, data)

    def render_unbatched(self, data) -> jax.Array:
        """One world, rendered by a 1-world context (MJX-Warp runs unbatched calls as one)."""
        rc, adr = self._context(1)
        rc = rc.pytree()
        d = mjx.refit_bvh(self._mx, self._warp_data(poses(data)), rc)
        packed, _, _ = mjx.render(self._mx, d, rc)
        return self._unpack(packed, adr)[0]

    def _unpack(self, packed: jax.Array, adr: int) -> jax.Array:
        n = self.size * self.size
        packed = packed[..., adr:adr + n]
        rgb = jnp.stack([(packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF], axis=-1)
        return rgb.astype(jnp.uint8).reshape(packed.shape[:-1] + (self.size, self.size, 3))


def _render_single(renderer: Renderer, data: mjx.Data) -> jax.Array:
    """Renders one world; a vmap over it would silently mismatch the 1-world context."""

    @jax.custom_batching.custom_vmap
    def f(d):
        return renderer.render_unbatched(d)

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
