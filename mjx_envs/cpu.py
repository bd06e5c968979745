"""MuJoCo's own C engine as a backend (`impl="cpu"`): the task's `mj_model` stepped by
`mujoco.batch.Batch` inside `jax.pure_callback`, so an env stays a pure function of arrays.

The physics state lives in `CpuData` (float32 arrays, like MJX's): the state components of
MuJoCo's mjSTATE_INTEGRATION row that change in these tasks (qpos, qvel, act, qacc_warmstart,
ctrl, mocap_pos, mocap_quat) plus the derived fields the task code reads (xpos, xquat,
site_xpos, geom_xpos), those a renderer needs, and the last substep's contact, constraint-row
and solver-iteration counts. A call writes the rows, steps every
simulation of the batch on a thread pool and reads the rows and derived fields back: the result
depends on the inputs alone, so jit, vmap (the callback receives the whole batch, over envs and
runs, in one call), `lax.scan`, checkpoints and resume behave as with MJX.

Semantics as `mjx.step`: after `step`, derived fields describe the state before the last
substep (as `mj_step`'s); after `forward`, the current state.

Divergence: MuJoCo resets a simulation whose accelerations blow up (mjWARN_BADQACC) and raises
for some bad states; both come back with NaN velocities, so the env's divergence guard keeps
the last good state and ends the episode, as on the other backends.
"""

from __future__ import annotations

import threading

import jax
import jax.numpy as jnp
import mujoco
import mujoco.batch
import numpy as np
from flax import struct

STATE_FIELDS = ("qpos", "qvel", "act", "qacc_warmstart", "ctrl", "mocap_pos", "mocap_quat")
# what the task code reads, and what Warp's batch renderer reads (pixels from this backend)
DERIVED_FIELDS = ("xpos", "xquat", "site_xpos", "geom_xpos", "geom_xmat", "cam_xpos",
                  "cam_xmat", "light_xpos", "light_xdir")
# diagnostics of the last substep (int32): contacts, constraint rows, solver iterations
COUNT_FIELDS = ("ncon", "nefc", "solver_niter")
_BAD_WARNINGS = [int(w) for w in (mujoco.mjtWarning.mjWARN_BADQACC,
                                   mujoco.mjtWarning.mjWARN_BADQPOS,
                                   mujoco.mjtWarning.mjWARN_BADQVEL)]


@struct.dataclass
class CpuData:
    """One simulation's state and derived fields (shapes as MjData's, float32)."""

    qpos: jax.Array
    qvel: jax.Array
    act: jax.Array
    qacc_warmstart: jax.Array
    ctrl: jax.Array
    mocap_pos: jax.Array
    mocap_quat: jax.Array
    xpos: jax.Array
    xquat: jax.Array
    site_xpos: jax.Array
    geom_xpos: jax.Array
    geom_xmat: jax.Array
    cam_xpos: jax.Array
    cam_xmat: jax.Array
    light_xpos: jax.Array
    light_xdir: jax.Array
    ncon: jax.Array
    nefc: jax.Array
    solver_niter: jax.Array

    def where(self, cond: jax.Array, other: "CpuData") -> "CpuData":
        """`other` where cond else self (MJX's `Data.where` convention)."""
        return jax.tree.map(lambda a, b: jnp.where(cond, b, a), self, other)


def _shapes(m: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
    d = mujoco.MjData(m)
    return {f: np.shape(getattr(d, f)) for f in STATE_FIELDS + DERIVED_FIELDS} | {
        f: () for f in COUNT_FIELDS}


class _Layout:
    """Fields packed side by side into one float32 vector per simulation: the callback moves
    one array each way (marshalling many small arrays cost more than the physics)."""

    def __init__(self, shapes: dict[str, tuple[int, ...]], fields: tuple[str, ...]):
        self.fields = fields
        self.shapes = {f: shapes[f] for f in fields}
        sizes = [int(np.prod(self.shapes[f], dtype=np.int64)) for f in fields]
        ends = np.cumsum(sizes)
        self.slices = {f: slice(int(e - n), int(e)) for f, n, e in zip(fields, sizes, ends)}
        self.size = int(ends[-1])

    def pack(self, data: CpuData) -> jax.Array:
        lead = data.qpos.shape[:-1]
        return jnp.concatenate([getattr(data, f).astype(jnp.float32).reshape(lead + (-1,))
                                for f in self.fields], axis=-1)

    def unpack(self, flat: jax.Array) -> dict[str, jax.Array]:
        lead = flat.shape[:-1]
        return {f: flat[..., self.slices[f]].reshape(lead + self.shapes[f]).astype(_dtype(f))
                for f in self.fields}


def _dtype(field: str):
    return jnp.int32 if field in COUNT_FIELDS else jnp.float32


class CpuPhysics:
    """`forward(data)` and `step(data, nstep)` for CpuData of one model, batched or not.

    Batches are made per batch size on first use and reused; a lock keeps one call at a time
    (XLA may run callbacks from several threads; a Batch allows one caller)."""

    def __init__(self, m: mujoco.MjModel, nthread: int = 0):
        self.mj_model = m
        self.nthread = int(nthread)
        self._shapes = _shapes(m)
        self._in = _Layout(self._shapes, STATE_FIELDS)
        self._out = _Layout(self._shapes, STATE_FIELDS + DERIVED_FIELDS + COUNT_FIELDS)
        self._batches: dict[int, tuple] = {}
        self._lock = threading.Lock()

    def make_data(self) -> CpuData:
        """The model's default state (MuJoCo's mj_resetData), derived fields at zero."""
        d = mujoco.MjData(self.mj_model)
        return CpuData(**{f: jnp.asarray(np.asarray(getattr(d, f), np.float32).reshape(s))
                          if f in STATE_FIELDS else jnp.zeros(s, _dtype(f))
                          for f, s in self._shapes.items()})

    def forward(self, data: CpuData) -> CpuData:
        """mj_forward: derived fields at the current state."""
        return self._call(data, 0)

    def step(self, data: CpuData, nstep: int) -> CpuData:
        """nstep calls of mj_step."""
        if nstep < 1:
            raise ValueError(f"nstep must be >= 1, got {nstep}")
        return self._call(data, int(nstep))

    # ------------------------------------------------------------------ the callback
    def _call(self, data: CpuData, nstep: int) -> CpuData:
        flat = self._in.pack(data)
        spec = jax.ShapeDtypeStruct(flat.shape[:-1] + (self._out.size,), jnp.float32)
        out = jax.pure_callback(lambda x: self._host(nstep, x), spec, flat,
                                vmap_method="expand_dims")
        return CpuData(**self._out.unpack(out))

    def _batch(self, n: int):
        if n not in self._batches:
            b = mujoco.batch.Batch(self.mj_model, n, nthread=self.nthread)
            b.reset()  # rows hold the model's defaults for the components we never write
            views = {f: b.bind(f).reshape(n, -1) for f in STATE_FIELDS}
            outs = {f: b.bind(f).reshape(n, -1) for f in DERIVED_FIELDS + COUNT_FIELDS}
            self._batches[n] = (b, views, outs)
        return self._batches[n]

    def _host(self, nstep: int, flat) -> np.ndarray:
        # one conversion: slicing the callback's argument itself is slow
        flat = np.array(flat, np.float32)
        with self._lock:
            return self._run(nstep, flat)

    def _run(self, nstep: int, flat: np.ndarray) -> np.ndarray:
        lead = flat.shape[:-1]
        flat = flat.reshape(-1, self._in.size)
        n = flat.shape[0]
        out = np.empty((n, self._out.size), np.float32)
        b, views, outs = self._batch(n)
        for f in STATE_FIELDS:
            views[f][...] = flat[:, self._in.slices[f]]
        warn0 = b.warning[..., 1].copy()  # (n, mjNWARNING) counts
        failed = np.zeros(n, bool)
        try:
            b.step(nstep=nstep) if nstep else b.forward()
        except mujoco.batch.SimulationError as e:
            failed[e.ids] = True
        rose = b.warning[..., 1] - warn0
        bad = failed | np.any(rose[:, _BAD_WARNINGS] > 0, axis=-1)
        for f in STATE_FIELDS:
            out[:, self._out.slices[f]] = views[f]
        for f in DERIVED_FIELDS + ("ncon", "nefc"):
            out[:, self._out.slices[f]] = outs[f]
        out[:, self._out.slices["solver_niter"]] = outs["solver_niter"].max(-1, keepdims=True)
        if bad.any():  # NaN velocities: the env's divergence guard reverts these steps
            out[bad, self._out.slices["qvel"]] = np.nan
        return out.reshape(lead + (self._out.size,))
