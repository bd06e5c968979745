"""Running one program: its runs vmapped, sharded over the local devices, evaluated every
interval, each run's rows written as `fac train` writes them, the stacked TrainState
checkpointed so a killed sweep resumes mid-program.

Sharding: `shard_map` over a 1-d mesh ("runs") of all local devices; each device runs
`vmap(train)` over its share. (Warp's FFI calls cannot be partitioned by GSPMD, so the split is
explicit.) A program's runs are padded with copies of its last run to a multiple of the device
count; padded results are dropped. Under `jax.distributed` each process runs its share of a
program on its local devices (`fac_jax.sweep.processes`), so every array stays addressable.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from fac_jax.sweep.programs import Program, Run
from fac_jax import loop, run_files
from fac_jax import methods as M
from fac_jax.agent import HParams
from fac_jax.config import TrainConfig
from fac_jax.progress import Progress, sub_chunk
from fac_jax.train import make_train, run_memory_bytes

AXIS = "runs"


def run_dir(out: str, run: Run) -> str:
    return os.path.join(out, "runs", run.name)


def run_config_json(run: Run) -> str:
    """What a run's config.json holds: its TrainConfig, or an own-folder method's own config
    (`Method.config_json`)."""
    m = M.get(run.method)
    return M.entry(m.config_json)(run.own) if m.config_json else run_files.config_json(run.cfg)


def is_done(out: str, run: Run) -> bool:
    return os.path.exists(os.path.join(run_dir(out, run), "status.json"))


def check_run_dirs(out: str, runs: list[Run]) -> None:
    """A run folder from an earlier sweep must hold the same config (else: a clear error,
    before anything compiles)."""
    for r in runs:
        path = os.path.join(run_dir(out, r), "config.json")
        if os.path.exists(path) and not run_files.same_config(path, run_config_json(r)):
            raise ValueError(f"{path} holds a different config than this sweep's run "
                             f"{r.name}; use another --out or delete that folder")


def make_mesh(devices=None) -> Mesh:
    return Mesh(np.array(devices if devices is not None else jax.local_devices()), (AXIS,))


def _sharded(mesh: Mesh, fn, n_in: int):
    """`fn` (batched over runs: `make_train(cfg, runs=local)`'s) over the mesh's devices,
    `local` runs each."""
    spec = P(AXIS)
    # check_vma off: scan carries inside the envs start unvarying and become per-run
    return jax.jit(jax.shard_map(fn, mesh=mesh, in_specs=(spec,) * n_in, out_specs=spec,
                                 check_vma=False))


def _stack(xs):
    return jax.tree.map(lambda *a: jnp.stack(a), *xs)


def device_memory_bytes(device) -> int:
    """What one device can hold: the allocator's limit on an accelerator, the host's
    physical memory on a CPU."""
    stats = device.memory_stats() if hasattr(device, "memory_stats") else None
    if stats and stats.get("bytes_limit"):
        return int(stats["bytes_limit"])
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


MEMORY_FILE = "run-memory.json"  # in a sweep's folder: run_memory_bytes by config


def memory_estimates(out: str | None, write: bool = False):
    """`run_memory_bytes`, remembered by config in out/MEMORY_FILE (`write`: add the new ones):
    every later process of the same sweep reads them instead of tracing `init` again (seconds
    per structure, paid by each one-program process), and so plans the same programs."""
    path = os.path.join(out, MEMORY_FILE) if out else None
    known = {}
    if path and os.path.isfile(path):
        with open(path) as f:
            known = json.load(f)

    def memory(cfg: TrainConfig) -> dict:
        # the backend too: env states differ in size between the C engine and Warp
        text = run_files.config_json(cfg) + jax.default_backend()
        key = hashlib.sha1(text.encode()).hexdigest()
        if key not in known:
            known[key] = run_memory_bytes(cfg)
            if path and write:
                run_files.replace_file(path, lambda f: json.dump(known, f, indent=1,
                                                                 sort_keys=True))
        return known[key]

    return memory


def runs_that_fit(cfg: TrainConfig, mesh: Mesh, fraction: float = 0.8,
                  memory=run_memory_bytes) -> int:
    """How many runs of `cfg` the mesh's devices hold together, from `memory(cfg)`
    (`run_memory_bytes` or its `memory_estimates`) and `fraction` of each device's memory; a
    run that fits no device alone is a clear error."""
    need = memory(cfg)
    have = fraction * device_memory_bytes(mesh.devices.flat[0])
    per_device = int(have // need["total_bytes"])
    if per_device < 1:
        gib = lambda b: f"{b / 2**30:.2f} GiB"  # noqa: E731
        raise ValueError(
            f"one {cfg.task} {cfg.obs_type} run needs ~{gib(need['total_bytes'])} (train state "
            f"{gib(need['state_bytes'])}: replay, success buffer, networks; update working set "
            f"{gib(need['work_bytes'])}) but a device holds {gib(have)} ({fraction:.0%} of its "
            "memory); lower replay_size (or success_buffer_episodes, num_envs, batch size)")
    return per_device * mesh.devices.size


def run_prior_params(run: Run) -> dict:
    """This run's prior params (its rates, scale, weights), for a program built from another
    run's config with the same `prior_signature`."""
    return {k: p.params for k, p in run.priors.items()}


def _finite(tree) -> np.ndarray:
    """Per run (leading axis): every float leaf finite."""
    oks = [jnp.all(jnp.isfinite(x.reshape(x.shape[0], -1)), axis=1)
           for x in jax.tree.leaves(tree) if jnp.issubdtype(x.dtype, jnp.floating)]
    return np.asarray(jax.device_get(jnp.stack(oks).all(axis=0)))


def run_program(prog: Program, out: str, mesh: Mesh, **options) -> bool:
    """Runs every run of `prog` into out/runs/NAME (each folder's config.json first) as its
    method runs (`Method.sweep`: `train_program`, `bc_program`, `prior_program`, Brax's
    trainers). Returns True when the program finished, False when stopped early."""
    for r in prog.runs:
        os.makedirs(run_dir(out, r), exist_ok=True)
        run_files.write_text(os.path.join(run_dir(out, r), "config.json"), run_config_json(r))
    return M.entry(M.get(prog.method).sweep)(prog, out, mesh, **options)


def _padded(prog: Program, mesh: Mesh) -> tuple[list[Run], int]:
    """The program's runs padded with copies of its last to a multiple of the devices, and
    the runs each device takes."""
    runs = list(prog.runs)
    padded = runs + [runs[-1]] * (-len(runs) % mesh.devices.size)
    return padded, len(padded) // mesh.devices.size


def bc_program(prog: Program, out: str, mesh: Mesh, **options) -> bool:
    """Behaviour cloning (in `init`: `agent.pretrain_demos`) and one evaluation, no RL."""
    return train_program(prog, out, mesh, evaluate_only=True, **options)


def train_program(prog: Program, out: str, mesh: Mesh, *, progress: bool = True,
                  stop_after_chunks: int | None = None, deadline: float | None = None,
                  checkpoint_every_s: float = 0.0, json_lines: bool | None = None,
                  label: str = "", evaluate_only: bool = False) -> bool:
    """Trains every run of `prog` vmapped through the shared host loop (`fac_jax.loop`);
    with `evaluate_only`, evaluates them once after init. Returns True when the program
    finished; False when stopped early: after `stop_after_chunks` chunks (as a kill would),
    or, with `deadline` (a `time.perf_counter()` value), before a chunk and its checkpoint
    would end past it (the checkpoint is written first, so the program resumes). A checkpoint
    is written after a chunk when `checkpoint_every_s` have passed since the last one (0:
    after every chunk). Each evaluation is printed (with `progress`) as a JSON line
    (`json_lines`, default: when stdout is not a terminal) or a short line after `label`
    (default: the program's id)."""
    runs = list(prog.runs)
    padded, local = _padded(prog, mesh)
    put = lambda t: jax.device_put(t, NamedSharding(mesh, P(AXIS)))  # noqa: E731
    init_j, chunks = _programs(runs[0], mesh, local, padded, put, evaluate_only)
    keys = put(jnp.stack([jax.random.key(r.seed) for r in padded]))
    hps = put(_stack([HParams.from_config(r.cfg.agent) for r in padded]))
    pri = put(_stack([run_prior_params(r) for r in padded]))
    ckpt = os.path.join(out, "programs", prog.id, "checkpoint.npz")
    os.makedirs(os.path.dirname(ckpt), exist_ok=True)
    t_start = time.perf_counter()
    ts, it, wall0, rows = init_j(keys, hps, pri), 0, 0.0, [[] for _ in runs]
    csvs = [os.path.join(run_dir(out, r), "metrics.csv") for r in runs]
    if os.path.exists(ckpt):
        ts, it, wall0, rows = loop.resume(ckpt, ts, csvs, chunks.per_iter)
        ts = put(ts)
    ok = np.ones(len(padded), bool)

    def after_eval(ts, new, frames):
        nonlocal ok
        ok &= _finite(ts.agent)
        for path, r in zip(csvs, rows):
            run_files.write_rows(path, r)
        return {"program": prog.id, "frames": frames,
                "eval_success_rate": [round(x["eval_success_rate"], 2) for x in new],
                "wall_time_s": round(new[0]["wall_time_s"], 1)}

    show = Progress(chunks.total * chunks.per_iter, f"{prog.id} ({len(runs)} runs)",
                    enabled=progress, done_frames=it * chunks.per_iter,
                    json_lines=json_lines, label=label or prog.id)
    saver = loop.Saver(ckpt, ts, deadline, checkpoint_every_s)
    ts, it, finished = loop.train_loop(chunks, ts, it, t_start - wall0, rows, saver=saver,
                                       show=show, after_eval=after_eval,
                                       stop_after_chunks=stop_after_chunks)
    show.close()
    if not finished:
        return False
    finish(prog, out, runs, dict(zip([r.name for r in runs], rows)), ok,
           time.perf_counter() - (t_start - wall0), mesh)
    if os.path.exists(ckpt):
        os.remove(ckpt)
    return True


def _programs(run0, mesh, local, padded, put, evaluate_only):
    """-> (init, `loop.Chunks`), each sharded over the mesh (`evaluate_only`: no chunks)."""
    trainer = make_train(run0.cfg, runs=local)
    per_iter = trainer.frames_per_iteration
    chunk, total = run_files.eval_schedule(run0.cfg, per_iter)
    if evaluate_only:
        chunk, total = 0, 0
    sub = sub_chunk(chunk) if chunk else 1
    iterate_j = _sharded(mesh, lambda ts: trainer.iterate(ts, sub), 1) if chunk else None
    eval_j = _sharded(mesh, trainer.evaluate, 2)

    def evaluate(ts, it):
        return eval_j(ts, put(jnp.stack([run_files.eval_key(r.seed, it) for r in padded])))

    return _sharded(mesh, trainer.init, 3), loop.Chunks(iterate=iterate_j, evaluate=evaluate,
                                                          sub=sub, chunk=chunk, total=total,
                                                          per_iter=per_iter)


def plot_runs(out: str, runs) -> None:
    """success.png and terms.png of each run from its metrics.csv (a run without one is
    skipped). A failed plot warns and does not stop the sweep: plots are derived files."""
    for r in runs:
        d = run_dir(out, r)
        try:
            rows = run_files.read_rows(os.path.join(d, "metrics.csv"))
            if rows:
                run_files.plot_success(rows, os.path.join(d, "success.png"), r.task)
                run_files.plot_terms(rows, os.path.join(d, "terms.png"), r.task)
        except Exception as e:  # noqa: BLE001 (a worker thread's side output: warn, go on)
            print(f"fac sweep: warning: no plots for {r.name}: {e!r}", file=sys.stderr)


def finish(prog: Program, out: str, runs: list[Run], rows: dict, ok, wall: float,
           mesh: Mesh) -> None:
    """Each run's status.json (done or failed, after `ok[i]`; `wall` seconds for all);
    `plot_runs` draws their plots."""
    end = time.time()
    for i, r in enumerate(runs):
        status = {"status": "done" if ok[i] else "failed", "program": prog.id,
                  "runs_in_program": len(runs), "program_wall_time_s": wall,
                  # when it ran: the report's device time counts programs side by side once
                  "program_end_unix": end, "program_start_unix": end - wall,
                  "wall_time_s_per_run": wall / len(runs), "devices": mesh.devices.size,
                  "device": str(mesh.devices.flat[0].device_kind),
                  "process": jax.process_index(), "processes": jax.process_count()}
        if not ok[i]:
            status["why"] = "non-finite agent parameters (diverged)"
        run_files.replace_file(os.path.join(run_dir(out, r), "status.json"),
                               lambda f, s=status: json.dump(s, f, indent=2))


def prior_program(prog: Program, out: str, mesh: Mesh, **_) -> bool:
    """The prior policy alone: cfg.eval_episodes episodes per run from the run's eval resets,
    its success rate (`priors.rates.rate_of`, as `priors.rates.success_rate` computes it)."""
    from priors.rates import rate_of
    from priors.rollouts import prior_rollout

    padded, local = _padded(prog, mesh)
    cfg = padded[0].cfg
    t0 = time.perf_counter()
    roll = prior_rollout(cfg.task, cfg.prior.policy, cfg.eval_episodes, impl=cfg.impl,
                         runs=local, action_repeat=cfg.action_repeat)
    put = lambda t: jax.device_put(t, NamedSharding(mesh, P(AXIS)))  # noqa: E731
    keys = put(jnp.stack([run_files.eval_key(r.seed, 0) for r in padded]))
    params = put(_stack([run_prior_params(r)["policy"] for r in padded]))
    won, ret, _ = jax.device_get(_sharded(mesh, roll, 2)(keys, params))
    wall = time.perf_counter() - t0
    ev = {"eval_success_rate": rate_of(won), "eval_return": ret.mean(axis=-1)}
    runs = list(prog.runs)
    rows = {}
    for i, r in enumerate(runs):
        rows[r.name] = [loop.row_of(None, ev, i, 0, wall)]
        run_files.write_rows(os.path.join(run_dir(out, r), "metrics.csv"), rows[r.name])
    finish(prog, out, runs, rows, np.ones(len(padded), bool), wall, mesh)
    return True

