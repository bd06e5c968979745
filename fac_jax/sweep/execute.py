"""Running one program: its runs vmapped, sharded over the local devices, evaluated every
interval, each run's rows written as `fac train` writes them, the stacked TrainState
checkpointed so a killed sweep resumes mid-program.

Sharding: `shard_map` over a 1-d mesh ("runs") of all local devices; each device runs
`vmap(train)` over its share. (Warp's FFI calls cannot be partitioned by GSPMD, so the split is
explicit.) A program's runs are padded with copies of its last run to a multiple of the device
count; padded results are dropped. Under `jax.distributed` each process runs its share of a
program on its local devices (`fac_jax.sweep.hosts`), so every array stays addressable.
"""

from __future__ import annotations

import json
import os
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from fac_jax.sweep.plan import Program, Run
from fac_jax import runner
from fac_jax.agent import HParams
from fac_jax.progress import Progress
from fac_jax.train import build_priors, make_train, run_memory_bytes

AXIS = "runs"


def run_dir(out: str, run: Run) -> str:
    return os.path.join(out, "runs", run.name)


def run_config_json(run: Run) -> str:
    """What a run's config.json holds: its TrainConfig, or its BraxConfig for Brax's
    trainers."""
    if run.brax is not None:
        from fac_jax.brax_train import config_json
        return config_json(run.brax)
    return runner.config_json(run.cfg)


def is_done(out: str, run: Run) -> bool:
    return os.path.exists(os.path.join(run_dir(out, run), "status.json"))


def check_run_dirs(out: str, runs: list[Run]) -> None:
    """A run folder from an earlier sweep must hold the same config (else: a clear error,
    before anything compiles)."""
    for r in runs:
        path = os.path.join(run_dir(out, r), "config.json")
        if os.path.exists(path):
            with open(path) as f:
                if json.load(f) != json.loads(run_config_json(r)):
                    raise ValueError(f"{path} holds a different config than this sweep's run "
                                     f"{r.name}; use another --out or delete that folder")


def make_mesh(devices=None) -> Mesh:
    return Mesh(np.array(devices if devices is not None else jax.local_devices()), (AXIS,))


def _sharded(mesh: Mesh, fn, n_in: int):
    spec = P(AXIS)
    # check_vma off: scan carries inside the envs start unvarying and become per-run
    return jax.jit(jax.shard_map(jax.vmap(fn), mesh=mesh, in_specs=(spec,) * n_in,
                                 out_specs=spec, check_vma=False))


def _stack(xs):
    return jax.tree.map(lambda *a: jnp.stack(a), *xs)


def device_memory_bytes(device) -> int:
    """What one device can hold: the allocator's limit on an accelerator, the host's
    physical memory on a CPU."""
    stats = device.memory_stats() if hasattr(device, "memory_stats") else None
    if stats and stats.get("bytes_limit"):
        return int(stats["bytes_limit"])
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def runs_that_fit(cfg, mesh: Mesh, fraction: float = 0.8) -> int:
    """How many runs of `cfg` the mesh's devices hold together, from `run_memory_bytes` and
    `fraction` of each device's memory; a run that fits no device alone is a clear error."""
    need = run_memory_bytes(cfg)
    have = fraction * device_memory_bytes(mesh.devices.flat[0])
    per_device = int(have // need["total_bytes"])
    if per_device < 1:
        gib = lambda b: f"{b / 2**30:.2f} GiB"  # noqa: E731
        raise ValueError(
            f"one {cfg.task} {cfg.obs} run needs ~{gib(need['total_bytes'])} (train state "
            f"{gib(need['state_bytes'])}: replay, success buffer, networks; update working set "
            f"{gib(need['work_bytes'])}) but a device holds {gib(have)} ({fraction:.0%} of its "
            "memory); lower replay_size (or success_buffer_episodes, num_envs, batch size)")
    return per_device * mesh.devices.size


def run_prior_params(run: Run) -> dict:
    """This run's prior params (its rates, scale, weights), for a program built from another
    run's config with the same `prior_signature`."""
    return {k: p.params for k, p in build_priors(run.cfg).items()}


def _finite(tree) -> np.ndarray:
    """Per run (leading axis): every float leaf finite."""
    oks = [jnp.all(jnp.isfinite(x.reshape(x.shape[0], -1)), axis=1)
           for x in jax.tree.leaves(tree) if jnp.issubdtype(x.dtype, jnp.floating)]
    return np.asarray(jax.device_get(jnp.stack(oks).all(axis=0)))


def run_program(prog: Program, out: str, mesh: Mesh, *, progress: bool = True,
                stop_after_chunks: int | None = None, deadline: float | None = None,
                checkpoint_every_s: float = 0.0) -> bool:
    """Trains (or evaluates) every run of `prog` into out/runs/NAME. Returns True when the
    program finished; False when stopped early: after `stop_after_chunks` chunks (as a kill
    would), or, with `deadline` (a `time.perf_counter()` value), before a chunk and its
    checkpoint would end past it (the checkpoint is written first, so the program resumes).
    A checkpoint is written after a chunk when `checkpoint_every_s` have passed since the
    last one (0: after every chunk)."""
    runs = list(prog.runs)
    n_dev = mesh.devices.size
    padded = runs + [runs[-1]] * (-len(runs) % n_dev)
    local = len(padded) // n_dev
    cfg = runs[0].cfg
    for r in runs:
        os.makedirs(run_dir(out, r), exist_ok=True)
        with open(os.path.join(run_dir(out, r), "config.json"), "w") as f:
            f.write(run_config_json(r))
    if prog.kind == "prior":
        return _prior_program(prog, out, mesh, padded, local)
    if prog.kind.startswith("brax-"):
        return _brax_program(prog, out, mesh, progress)

    init_j, run_j, eval_j, per_iter, chunk, total = _programs(prog, cfg, mesh, local)
    put = lambda t: jax.device_put(t, NamedSharding(mesh, P(AXIS)))  # noqa: E731
    keys = put(jnp.stack([jax.random.key(r.seed) for r in padded]))
    hps = put(_stack([HParams.from_config(r.cfg.agent) for r in padded]))
    pri = put(_stack([run_prior_params(r) for r in padded]))

    prog_dir = os.path.join(out, "programs", prog.id)
    os.makedirs(prog_dir, exist_ok=True)
    ckpt = os.path.join(prog_dir, "checkpoint.npz")
    t_start = time.perf_counter()
    ts, it, wall0, rows = _resume(ckpt, init_j(keys, hps, pri), put, out, runs, per_iter)
    t0 = t_start - wall0
    ok = np.ones(len(padded), bool)
    show = Progress(total * per_iter, f"{prog.id} ({len(runs)} runs)", enabled=progress,
                    done_frames=it * per_iter)
    t_call, it_start = time.perf_counter(), it
    saver = _Saver(ckpt, ts, deadline, checkpoint_every_s)
    chunks, wall = 0, wall0
    while True:
        if it < total:
            killed = stop_after_chunks is not None and chunks >= stop_after_chunks
            if killed or (chunks > 0 and saver.out_of_time()):
                if not killed:
                    saver.save_if_behind(ts, it, wall)
                show.close()
                return False
            chunks += 1
            t_chunk = time.perf_counter()
            ts, m = run_j(ts)
            it += chunk
            m = jax.device_get(m)
            saver.chunk_s = time.perf_counter() - t_chunk  # the latest (the first compiles)
        else:
            m = None
        ev_keys = put(jnp.stack([runner.eval_key(r.seed, it) for r in padded]))
        ev = jax.device_get(eval_j(ts, ev_keys))
        ok &= _finite(ts.agent)
        wall = time.perf_counter() - t0
        _append_rows(out, runs, rows, m, ev, it * per_iter, wall)
        rates = [round(float(x), 2) for x in ev["eval_success_rate"][:len(runs)]]
        show.update(it * per_iter, len(runs) * (it - it_start) * per_iter
                    / max(time.perf_counter() - t_call, 1e-9), float(np.mean(rates)))
        show.row({"program": prog.id, "frames": it * per_iter, "eval_success_rate": rates,
                  "wall_time_s": round(wall, 1)})
        if it >= total:
            break
        saver.after_chunk(ts, it, wall)
    show.close()
    _finish(prog, out, runs, rows, ok, time.perf_counter() - t0, mesh)
    if os.path.exists(ckpt):
        os.remove(ckpt)
    return True


def _programs(prog, cfg, mesh, local):
    """-> (init, run one chunk, evaluate), each sharded over the mesh, and frames per
    iteration, iterations per chunk, total iterations (0, 0 for BC: evaluated as it is)."""
    init, run, evaluate = make_train(cfg, num_runs=local, vmapped=True)
    per_iter = run.frames_per_iteration
    chunk, total = runner.eval_schedule(cfg, per_iter)
    if prog.kind == "bc":
        chunk, total = 0, 0  # behaviour cloning happens in init
    run_j = _sharded(mesh, lambda ts: run(ts, chunk), 1) if chunk else None
    return (_sharded(mesh, init, 3), run_j, _sharded(mesh, evaluate, 2), per_iter, chunk,
            total)


def _resume(ckpt, ts, put, out, runs, per_iter):
    """-> (train state, iterations done, wall time so far, metrics rows per run): from the
    program's checkpoint if there is one (rows past it are dropped), else from `ts`."""
    rows = {r.name: [] for r in runs}
    if not os.path.exists(ckpt):
        return ts, 0, 0.0, rows
    ts, it, wall0 = runner.load_checkpoint(ckpt, ts)
    for r in runs:
        old = runner.read_rows(os.path.join(run_dir(out, r), "metrics.csv"))
        rows[r.name] = [x for x in old if int(x["frames"]) <= it * per_iter]
    return put(ts), it, wall0, rows


class _Saver:
    """When a program's checkpoint is written: after a chunk once `every_s` have passed since
    the last one, and at a deadline stop if the newest chunk is not saved yet
    (`save_if_behind`). `out_of_time()`: the next chunk and its checkpoint would end past
    `deadline`."""

    def __init__(self, path, ts, deadline, every_s):
        self.path, self.deadline, self.every_s = path, deadline, every_s
        self.saved_at = self.chunk_end = time.perf_counter()
        self.chunk_s = 0.0
        # until one is timed, assume a checkpoint writes at 0.5 GB/s
        self.save_s = sum(x.nbytes for x in jax.tree.leaves(ts) if hasattr(x, "nbytes")) / 0.5e9

    def out_of_time(self) -> bool:
        return (self.deadline is not None
                and time.perf_counter() + self.chunk_s + self.save_s > self.deadline)

    def after_chunk(self, ts, it, wall):
        self.chunk_end = time.perf_counter()
        if self.chunk_end - self.saved_at >= self.every_s:
            runner.save_checkpoint(self.path, ts, it, wall)
            self.saved_at = time.perf_counter()
            self.save_s = self.saved_at - self.chunk_end

    def save_if_behind(self, ts, it, wall):
        if self.saved_at < self.chunk_end:  # the newest chunk is not in the checkpoint
            runner.save_checkpoint(self.path, ts, it, wall)


def _append_rows(out, runs, rows, m, ev, frames, wall):
    """One metrics row per run (m: the chunk's training metrics, None when only evaluated),
    each run's metrics.csv rewritten."""
    for i, r in enumerate(runs):
        if m is None:
            row = {"frames": frames, "wall_time_s": wall,
                   "eval_success_rate": float(ev["eval_success_rate"][i]),
                   "eval_return": float(ev["eval_return"][i])}
        else:
            row = runner.metrics_row(jax.tree.map(lambda x: x[i], m),
                                     jax.tree.map(lambda x: x[i], ev), frames, wall)
        rows[r.name].append(row)
        runner.write_rows(os.path.join(run_dir(out, r), "metrics.csv"), rows[r.name])


def _finish(prog, out, runs, rows, ok, wall, mesh):
    for i, r in enumerate(runs):
        if rows[r.name]:
            runner.plot_success(rows[r.name], os.path.join(run_dir(out, r), "success.png"), r.task)
        status = {"status": "done" if ok[i] else "failed", "program": prog.id,
                  "runs_in_program": len(runs), "program_wall_time_s": wall,
                  "wall_time_s_per_run": wall / len(runs), "devices": mesh.devices.size,
                  "device": str(mesh.devices.flat[0].device_kind),
                  "process": jax.process_index(), "processes": jax.process_count()}
        if not ok[i]:
            status["why"] = "non-finite agent parameters (diverged)"
        tmp = os.path.join(run_dir(out, r), "status.json.tmp")
        with open(tmp, "w") as f:
            json.dump(status, f, indent=2)
        os.replace(tmp, os.path.join(run_dir(out, r), "status.json"))


def _prior_program(prog, out, mesh, padded, local):
    """The prior policy alone: cfg.eval_episodes episodes per run, its success rate."""
    from priors.rollout import prior_rollout

    cfg = padded[0].cfg
    t0 = time.perf_counter()
    roll = prior_rollout(cfg.task, cfg.prior.policy, cfg.eval_episodes, impl=cfg.impl,
                         num_runs=local, vmapped=True, action_repeat=cfg.action_repeat)
    put = lambda t: jax.device_put(t, NamedSharding(mesh, P(AXIS)))  # noqa: E731
    keys = put(jnp.stack([runner.eval_key(r.seed, 0) for r in padded]))
    params = put(_stack([run_prior_params(r)["policy"] for r in padded]))
    won, ret, _ = jax.device_get(_sharded(mesh, roll, 2)(keys, params))
    wall = time.perf_counter() - t0
    runs = list(prog.runs)
    rows = {}
    for i, r in enumerate(runs):
        rows[r.name] = [{"frames": 0, "eval_success_rate": float(won[i].mean()),
                         "eval_return": float(ret[i].mean()), "wall_time_s": wall}]
        runner.write_rows(os.path.join(run_dir(out, r), "metrics.csv"), rows[r.name])
    _finish(prog, out, runs, rows, np.ones(len(padded), bool), wall, mesh)
    return True


def _brax_program(prog, out, mesh, progress):
    """Brax's trainer, one run after another (no checkpoint: a killed run starts again)."""
    from fac_jax.brax_train import train_brax

    for r in prog.runs:
        t0 = time.perf_counter()
        rows = train_brax(r.brax, run_dir(out, r), progress=progress)
        ok = np.array([bool(rows) and all(np.isfinite(x["eval_return"]) for x in rows)])
        _finish(Program(prog.id, prog.kind, (r,)), out, [r], {r.name: rows}, ok,
                time.perf_counter() - t0, mesh)
    return True
