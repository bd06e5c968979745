"""`fac bench`: throughput, compile time measured apart, one JSON-ready dict per measurement.

- `bench_env`: env steps/s of a jitted `lax.scan` over a vectorized env (random actions).
- `bench_train`: `make_train`'s jitted `run` (env steps, priors, replay, gradient updates),
  vmapped over `runs` seeds as a sweep would run them.
- `profile_train`: one traced run, GPU time per kernel category, the cost of one update and
  the card's bound for it (`update_cost`, `PEAKS`)."""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp

import mjx_envs

from fac_jax import config as C
from fac_jax.agent import Networks, update
from fac_jax.train import RUNS_AXIS, make_train

# Dense peak rates per card (NVIDIA's data sheets, SXM parts): FLOP/s for float32 matmuls and
# convolutions on tensor cores (TF32, XLA's default on these cards), for bfloat16, and HBM
# bytes/s.
PEAKS = {"H100": {"tf32": 494.7e12, "bf16": 989.4e12, "hbm": 3.35e12},
         "H200": {"tf32": 494.7e12, "bf16": 989.4e12, "hbm": 4.8e12}}


def bench_env(task: str, num_envs: int, *, impl: str | None = None, obs: str = "state",
              steps: int = 20, action_repeat: int = 1, profile: str | None = None,
              runs: int = 1, lazy_resets: bool = True) -> dict:
    """One env step = one Meta-World step (5 physics substeps). With action_repeat=1 every env
    step of a pixel env renders a frame (the worst case; training renders every 2nd).
    `profile`: a directory; one more timed rollout is traced there (jax.profiler) and the
    result gains `trace`: GPU time per kernel category (sim, render, xla). `runs` > 1: that
    many copies of the batch vmapped, as a sweep's runs are; `lazy_resets` False resets them
    on every step (what a vmap without `vmap_axis` does)."""
    if steps < 1 or runs < 1:
        raise ValueError(f"steps and runs must be >= 1, got {steps}, {runs}")
    axis = RUNS_AXIS if runs > 1 and lazy_resets else None
    env = mjx_envs.make_vec(task, num_envs, obs=obs, impl=impl, action_repeat=action_repeat,
                            num_runs=runs, max_worlds=num_envs * runs,
                            lazy_reset=runs == 1 or lazy_resets, vmap_axis=axis)

    def rollout(state, key):
        def body(s, k):
            a = jax.random.uniform(k, (num_envs, mjx_envs.ACTION_SIZE), minval=-1.0, maxval=1.0)
            return env.step(s, a), s.metrics["success"].mean()
        return jax.lax.scan(body, state, jax.random.split(key, steps))

    if runs > 1:  # each copy its own keys
        vmapped = jax.vmap(rollout, axis_name=axis)
        run = jax.jit(lambda s, k: vmapped(s, jax.random.split(k, runs)))
        state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.key(0), runs))
    else:
        run = jax.jit(rollout)
        state = jax.jit(env.reset)(jax.random.key(0))
    t0 = time.perf_counter()
    compiled = run.lower(state, jax.random.key(1)).compile()
    compile_s = time.perf_counter() - t0
    out = compiled(state, jax.random.key(1))
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    out = compiled(out[0], jax.random.key(2))
    jax.block_until_ready(out)
    run_s = time.perf_counter() - t0
    n = runs * num_envs * action_repeat
    extra = {}
    if profile:
        t0 = time.perf_counter()
        with jax.profiler.trace(profile, create_perfetto_trace=True):
            jax.block_until_ready(compiled(out[0], jax.random.key(3)))
        extra["trace"] = summarize_trace(profile, time.perf_counter() - t0)
    return extra | {"task": mjx_envs.canonical_task(task), "num_envs": num_envs, "obs": obs,
            "impl": env.task_env.impl, "action_repeat": action_repeat, "runs": runs,
            "resets": "lazy" if lazy_resets or runs == 1 else "every step",
            "env_steps_per_s": n * steps / run_s, "compile_s": compile_s, "timed_steps": steps,
            "device": str(jax.devices()[0]), "backend": jax.default_backend()}


def _steady(cfg: C.TrainConfig | C.Resolved, **agent) -> C.Resolved:
    """`cfg` resolved, without seed frames (every timed iteration does its updates) and with
    `agent` fields replaced (the priors stay as built)."""
    res = C.resolve(cfg)
    c = dataclasses.replace(res.cfg, seed_frames=0,
                            agent=dataclasses.replace(res.cfg.agent, **agent))
    return dataclasses.replace(res, cfg=c)


def _compiled(res: C.Resolved, runs: int, iterations: int, lazy_resets: bool = True):
    """(trainer, `run` of `iterations` iterations compiled for `runs` vmapped runs, its
    initial state, compile seconds). `lazy_resets` False: vmapped runs reset every step."""
    axis = RUNS_AXIS if runs > 1 and lazy_resets else None
    trainer = make_train(res, num_runs=runs, vmap_axis=axis)
    init, run, _ = trainer
    keys = jax.random.split(jax.random.key(res.cfg.seed), runs)
    if runs > 1:
        init_j = jax.jit(jax.vmap(init, axis_name=axis))
        run_j = jax.jit(jax.vmap(lambda ts: run(ts, iterations), axis_name=axis))
    else:
        init_j = jax.jit(lambda k: init(k[0]))
        run_j = jax.jit(lambda ts: run(ts, iterations))
    ts = init_j(keys)
    t0 = time.perf_counter()
    compiled = run_j.lower(ts).compile()
    return trainer, compiled, ts, time.perf_counter() - t0


def _warm(compiled, ts, cfg: C.TrainConfig):
    """`ts` after calls of `compiled` until every run's last iteration updates (the replay
    past its n-step minimum)."""
    for _ in range(1 + cfg.agent.nstep + cfg.frame_stack):
        ts, m = compiled(ts)
        if bool(jnp.all(m["updated"][..., -1] > 0)):
            break
    return ts


def bench_train(cfg: C.TrainConfig | C.Resolved, runs: int = 1, iterations: int = 50,
                lazy_resets: bool = True) -> dict:
    """Times `iterations` iterations of all envs (after the seed frames, so every iteration
    does its gradient updates) for `runs` vmapped runs (`lazy_resets` False: their envs reset
    on every step, as a vmap without `vmap_axis` does)."""
    if runs < 1 or iterations < 1:
        raise ValueError(f"runs and iterations must be >= 1, got {runs}, {iterations}")
    res = _steady(cfg)
    cfg = res.cfg
    trainer, compiled, ts, compile_s = _compiled(res, runs, iterations, lazy_resets)
    ts = _warm(compiled, ts, cfg)
    t0 = time.perf_counter()
    ts, m = compiled(ts)
    jax.block_until_ready(m)
    run_s = time.perf_counter() - t0
    frames = runs * iterations * trainer.frames_per_iteration
    # counted, not assumed: an iteration before the replay's minimum does none
    updates = int(jnp.sum(m["updated"])) * trainer.setup.sizes.updates_per_iteration
    per_run_fps = frames / runs / run_s
    return {"task": cfg.task, "obs": cfg.obs, "num_envs": cfg.num_envs, "runs": runs,
            "hidden_dim": cfg.agent.hidden_dim, "batch_size": cfg.agent.batch_size,
            "frames_per_s": frames / run_s, "updates_per_s": updates / run_s,
            "runs_of_100k_frames_per_hour": 3600 * per_run_fps * runs / 100_000,
            "compile_s": compile_s, "timed_iterations": iterations, "timed_updates": updates,
            "resets": "lazy" if lazy_resets or runs == 1 else "every step",
            "device": str(jax.devices()[0].device_kind), "backend": jax.default_backend()}


# Warp kernels are named `<function>_<hash>_cuda_kernel_forward`; the batch renderer's are the
# ray-casting ones. Everything else on the GPU is XLA's (network updates, replay, glue).
RENDER_WORDS = ("render", "ray", "bvh", "pixel", "image", "camera", "light", "shade")


def kernel_category(name: str) -> str:
    low = name.lower()
    if "cuda_kernel" in low or low.startswith("wp_"):
        return "render" if any(w in low for w in RENDER_WORDS) else "sim"
    if "memcpy" in low or "memset" in low:
        return "memcpy"
    return "xla"


def summarize_trace(trace_dir: str, wall_s: float, top: int = 30) -> dict:
    """GPU time per kernel category from a `jax.profiler` perfetto trace: where the time of a
    traced run goes (sim, render, XLA), and how busy the GPU was over `wall_s`."""
    import glob
    import gzip
    import json

    import os

    paths = glob.glob(f"{trace_dir}/**/*trace.json.gz", recursive=True)
    if not paths:
        return {"error": f"no trace under {trace_dir}"}
    with gzip.open(max(paths, key=os.path.getmtime)) as f:  # this run's, not an older one
        events = json.load(f)["traceEvents"]
    procs = {e["pid"]: e["args"].get("name", "") for e in events
             if e.get("ph") == "M" and e.get("name") == "process_name"}
    gpu = {pid for pid, n in procs.items() if "gpu" in n.lower() or "/device:" in n.lower()}
    by_kernel: dict[str, float] = {}
    spans = []
    for e in events:
        if e.get("ph") == "X" and e.get("pid") in gpu and "dur" in e:
            by_kernel[e["name"]] = by_kernel.get(e["name"], 0.0) + e["dur"] * 1e-6
            spans.append((e["ts"], e["ts"] + e["dur"]))
    busy, end = 0.0, -1.0  # union of kernel intervals (several streams overlap)
    for a, b in sorted(spans):
        if b > end:
            busy += (b - max(a, end)) * 1e-6
            end = b
    cats: dict[str, float] = {}
    for name, t in by_kernel.items():
        cats[kernel_category(name)] = cats.get(kernel_category(name), 0.0) + t
    total = sum(cats.values()) or 1.0
    return {"gpu_busy_s": busy, "wall_s": wall_s, "busy_fraction": busy / wall_s,
            "kernel_s_by_category": cats,
            "fraction_by_category": {k: v / total for k, v in cats.items()},
            "kernels": len(by_kernel), "launches": len(spans),
            "top_kernels": sorted(([n[:120], round(t, 4), kernel_category(n)]
                                   for n, t in by_kernel.items()), key=lambda x: -x[1])[:top]}


def update_cost(cfg: C.TrainConfig | C.Resolved) -> dict:
    """One gradient update as XLA compiles it for this device: its floating-point operations
    and bytes accessed (XLA's cost analysis), and, on a card in PEAKS, the shortest time those
    allow (`bound_s_per_update`: the larger of FLOPs over the peak rate of the encoder's dtype
    and bytes over the memory bandwidth)."""
    trainer = make_train(cfg)
    cfg = trainer.setup.cfg
    ts = jax.eval_shape(trainer.init, jax.random.key(0))
    nets = Networks(cfg.agent, cfg.obs == "pixels")
    b, f = cfg.agent.batch_size, jax.ShapeDtypeStruct
    obs = f((b,) + ts.env_state.obs.shape[1:], ts.env_state.obs.dtype)
    vec = lambda *shape: f((b,) + shape, jnp.float32)  # noqa: E731
    batch = {"obs": obs, "next_obs": obs, "action": vec(4), "prior_action": vec(4),
             "return": vec(), "discount": vec(), "valid": vec()}
    succ = {"obs": obs, "action": vec(4), "valid": vec()}
    compiled = jax.jit(lambda ag, hp, bt, sc, k: update(nets, ag, hp, bt, sc, k, 0.2, 1.0)).lower(
        ts.agent, ts.hparams, batch, succ, jax.random.key(0)).compile()
    cost = compiled.cost_analysis()
    cost = cost[0] if isinstance(cost, (list, tuple)) else cost
    out = {"update_gflop": cost.get("flops", 0.0) / 1e9,
           "update_gbytes": cost.get("bytes accessed", 0.0) / 1e9}
    kind = str(jax.devices()[0].device_kind)
    peak = next((v for k, v in PEAKS.items() if k in kind), None)
    if peak:
        rate = peak["bf16" if cfg.agent.encoder_dtype == "bfloat16" else "tf32"]
        out["bound_s_per_update"] = max(out["update_gflop"] * 1e9 / rate,
                                        out["update_gbytes"] * 1e9 / peak["hbm"])
    return out


def profile_train(cfg: C.TrainConfig | C.Resolved, iterations: int, trace_dir: str,
                  runs: int = 1) -> dict:
    """One traced call of `run` (`iterations` iterations of `runs` vmapped runs, compiled and
    warmed first), summarised by `summarize_trace`; plus the same config with one gradient
    update per iteration, so the cost of one update and of everything else per iteration
    (all runs together) follow from the two timings."""
    if runs < 1 or iterations < 1:
        raise ValueError(f"runs and iterations must be >= 1, got {runs}, {iterations}")
    res = _steady(cfg)
    cfg = res.cfg
    out = {"task": cfg.task, "obs": cfg.obs, "num_envs": cfg.num_envs, "runs": runs,
           "device": str(jax.devices()[0].device_kind)}
    times = {}
    for utd in (cfg.agent.utd, 1.0 / cfg.num_envs):
        _, compiled, ts, _ = _compiled(_steady(res, utd=utd), runs, iterations)
        ts = _warm(compiled, ts, cfg)
        jax.block_until_ready(ts)
        t0 = time.perf_counter()
        if utd == cfg.agent.utd:
            with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
                ts, m = compiled(ts)
                jax.block_until_ready(m)
            wall = time.perf_counter() - t0
            out["trace"] = summarize_trace(trace_dir, wall)
            t0 = time.perf_counter()
            ts, m = compiled(ts)  # untraced timing
            jax.block_until_ready(m)
        else:
            ts, m = compiled(ts)
            jax.block_until_ready(m)
        times[utd] = (time.perf_counter() - t0) / iterations
    u_hi = round(cfg.agent.utd * cfg.num_envs)
    per_update = (times[cfg.agent.utd] - times[1.0 / cfg.num_envs]) / max(u_hi - 1, 1)
    per_iter = times[cfg.agent.utd]
    out |= {"s_per_iteration": per_iter, "updates_per_iteration": u_hi,
            "s_per_update": per_update, "update_fraction": u_hi * per_update / per_iter,
            "s_per_iteration_without_updates": per_iter - u_hi * per_update,
            "s_for_100k_frames": per_iter * 100_000 / (cfg.num_envs * cfg.action_repeat)}
    out["runs_of_100k_frames_per_hour"] = runs * 3600 / out["s_for_100k_frames"]
    out |= update_cost(res)  # one run's update: `runs` of them share each update step
    if "bound_s_per_update" in out:
        out["update_fraction_of_bound"] = runs * out["bound_s_per_update"] / per_update
    return out
