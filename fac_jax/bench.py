"""`fac bench`: throughput, compile time measured apart, one JSON-ready dict per measurement.

- `bench_env`: env steps/s of a jitted `lax.scan` over a vectorized env (random actions).
- `bench_train`: `make_train`'s jitted `iterate` (env steps, priors, replay, gradient updates),
  vmapped over `runs` seeds as a sweep would run them.
- `profile_train`: one traced run, GPU time per kernel category and per part of an iteration
  (`fac_jax.trace`), the cost of one update and its roofline on the card (`update_cost`,
  `PEAKS`)."""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp

import mjx_envs

from fac_jax import config as C
from fac_jax.agent import update
from fac_jax.trace import summarize_trace
from fac_jax.train import make_train

# Dense peak rates per card (NVIDIA's data sheets, SXM parts): FLOP/s for float32 matmuls and
# convolutions on tensor cores (TF32, XLA's default on these cards), for bfloat16, and HBM
# bytes/s.
PEAKS = {"H100": {"tf32": 494.7e12, "bf16": 989.4e12, "hbm": 3.35e12},
         "H200": {"tf32": 494.7e12, "bf16": 989.4e12, "hbm": 4.8e12}}


def bench_env(task: str, num_envs: int, *, impl: str | None = None, obs_type: str = "state",
              steps: int = 20, action_repeat: int = 1, profile: str | None = None,
              runs: int = 1, lazy_resets: bool = True) -> dict:
    """One env step = one Meta-World step (5 physics substeps). With action_repeat=1 every env
    step of a pixel env renders a frame (the worst case; training renders every 2nd).
    `profile`: a directory; one more timed rollout is traced there (jax.profiler) and the
    result gains `trace`: GPU time per kernel category (sim, render, xla). `runs` > 1: that
    many copies of the batch vmapped, as a sweep's runs are; `lazy_resets` False resets them
    on every step."""
    if steps < 1 or runs < 1:
        raise ValueError(f"steps and runs must be >= 1, got {steps}, {runs}")
    env = mjx_envs.make_vec(task, num_envs, obs_type=obs_type, impl=impl,
                            action_repeat=action_repeat,
                            max_worlds=num_envs * runs, lazy_reset=runs == 1 or lazy_resets)

    def rollout(state, key):
        def body(s, k):
            a = jax.random.uniform(k, (num_envs, mjx_envs.ACTION_SIZE), minval=-1.0, maxval=1.0)
            return env.step(s, a), s.metrics["success"].mean()
        return jax.lax.scan(body, state, jax.random.split(key, steps))

    if runs > 1:  # each copy its own keys
        vmapped = jax.vmap(rollout)
        jitted = jax.jit(lambda s, k: vmapped(s, jax.random.split(k, runs)))
        state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.key(0), runs))
    else:
        jitted = jax.jit(rollout)
        state = jax.jit(env.reset)(jax.random.key(0))
    t0 = time.perf_counter()
    compiled = jitted.lower(state, jax.random.key(1)).compile()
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
    return extra | {
        "task": mjx_envs.canonical_task(task), "num_envs": num_envs, "obs_type": obs_type,
        "impl": env.task_env.impl, "action_repeat": action_repeat, "runs": runs,
        "resets": "lazy" if lazy_resets or runs == 1 else "every step",
        "env_steps_per_s": n * steps / run_s, "compile_s": compile_s, "timed_steps": steps,
        "device": str(jax.devices()[0]), "backend": jax.default_backend()}


def _steady(cfg: C.TrainConfig, **agent) -> C.TrainConfig:
    """`cfg` without seed frames (every timed iteration does its updates) and with `agent`
    fields replaced."""
    return dataclasses.replace(cfg, seed_frames=0, agent=dataclasses.replace(cfg.agent, **agent))


def _compiled(cfg: C.TrainConfig, runs: int, iterations: int, lazy_resets: bool = True):
    """(trainer, `iterate` of `iterations` iterations compiled for `runs` runs, its initial
    state, compile seconds). `lazy_resets` False: the runs' envs reset every step."""
    trainer = make_train(cfg, runs=runs, lazy_resets=lazy_resets)
    ts = jax.jit(trainer.init)(jax.random.split(jax.random.key(cfg.seed), runs))
    t0 = time.perf_counter()
    compiled = jax.jit(lambda ts: trainer.iterate(ts, iterations)).lower(ts).compile()
    return trainer, compiled, ts, time.perf_counter() - t0


def _warm(compiled, ts, cfg: C.TrainConfig):
    """`ts` after calls of `compiled` until every run's last iteration updates (the replay
    past its n-step minimum)."""
    for _ in range(1 + cfg.agent.nstep + cfg.frame_stack):
        ts, m = compiled(ts)
        if bool(jnp.all(m["updated"][..., -1] > 0)):
            break
    return ts


def bench_train(cfg: C.TrainConfig, runs: int = 1, iterations: int = 50,
                lazy_resets: bool = True, before_timing=None) -> dict:
    """Times `iterations` iterations of all envs (after the seed frames, so every iteration
    does its gradient updates) for `runs` runs of one program (`lazy_resets` False: their envs
    reset on every step). `before_timing()`, if given, is called once compiled and warm (e.g.
    to start processes' timed calls together)."""
    if runs < 1 or iterations < 1:
        raise ValueError(f"runs and iterations must be >= 1, got {runs}, {iterations}")
    cfg = _steady(cfg)
    trainer, compiled, ts, compile_s = _compiled(cfg, runs, iterations, lazy_resets)
    ts = _warm(compiled, ts, cfg)
    if before_timing is not None:
        before_timing()
    start = time.time()
    t0 = time.perf_counter()
    ts, m = compiled(ts)
    jax.block_until_ready(m)
    run_s = time.perf_counter() - t0
    frames = runs * iterations * trainer.frames_per_iteration
    # counted, not assumed: an iteration before the replay's minimum does none
    updates = int(jnp.sum(m["updated"])) * trainer.setup.sizes.updates_per_iteration
    per_run_fps = frames / runs / run_s
    return {"task": cfg.task, "obs_type": cfg.obs_type, "num_envs": cfg.num_envs, "runs": runs,
            "hidden_dim": cfg.agent.hidden_dim, "batch_size": cfg.agent.batch_size,
            "encoder_dtype": cfg.agent.encoder_dtype, "encoder_conv": cfg.agent.encoder_conv,
            "frames_per_s": frames / run_s, "updates_per_s": updates / run_s,
            "runs_of_100k_frames_per_hour": 3600 * per_run_fps * runs / 100_000,
            "compile_s": compile_s, "timed_iterations": iterations, "timed_updates": updates,
            "timed_frames": frames, "timed_start_unix": start, "timed_end_unix": start + run_s,
            "resets": "lazy" if lazy_resets or runs == 1 else "every step",
            "device": str(jax.devices()[0].device_kind), "backend": jax.default_backend()}


def update_cost(cfg: C.TrainConfig) -> dict:
    """One gradient update as XLA compiles it for this device: its floating-point operations
    and bytes accessed (XLA's cost analysis), and, on a card in PEAKS, its roofline: the
    shortest time those allow (`bound_s_per_update`: the larger of FLOPs over the peak rate
    of the encoder's dtype and bytes over the memory bandwidth) and which of the two binds."""
    trainer = make_train(cfg)
    ts = jax.eval_shape(trainer.init, jax.random.key(0))
    nets, actions = trainer.setup.nets, trainer.setup.venv.action_size
    b, f = cfg.agent.batch_size, jax.ShapeDtypeStruct
    obs = f((b,) + ts.env_state.obs.shape[1:], ts.env_state.obs.dtype)
    vec = lambda *shape: f((b,) + shape, jnp.float32)  # noqa: E731
    batch = {"obs": obs, "next_obs": obs, "action": vec(actions), "prior_action": vec(actions),
             "return": vec(), "discount": vec(), "valid": vec()}
    succ = {"obs": obs, "action": vec(actions), "valid": vec()}
    compiled = jax.jit(lambda ag, hp, bt, sc, k: update(nets, ag, hp, bt, sc, k, 0.2, 1.0)).lower(
        ts.agent, ts.hparams, batch, succ, jax.random.key(0)).compile()
    cost = compiled.cost_analysis()
    cost = cost[0] if isinstance(cost, (list, tuple)) else cost
    out = {"update_gflop": cost.get("flops", 0.0) / 1e9,
           "update_gbytes": cost.get("bytes accessed", 0.0) / 1e9}
    out["update_flop_per_byte"] = out["update_gflop"] / max(out["update_gbytes"], 1e-12)
    kind = str(jax.devices()[0].device_kind)
    peak = next((v for k, v in PEAKS.items() if k in kind), None)
    if peak:
        rate = peak["bf16" if cfg.agent.encoder_dtype == "bfloat16" else "tf32"]
        t_flop, t_byte = out["update_gflop"] * 1e9 / rate, out["update_gbytes"] * 1e9 / peak["hbm"]
        out |= {"bound_s_per_update": max(t_flop, t_byte),
                "bound_by": "compute" if t_flop >= t_byte else "memory",
                "peak_tflop_s": rate / 1e12, "peak_hbm_gb_s": peak["hbm"] / 1e9}
    return out


def _time_call(compiled, ts, iterations: int):
    """(ts, seconds per iteration) of one call of `compiled`."""
    t0 = time.perf_counter()
    ts, m = compiled(ts)
    jax.block_until_ready(m)
    return ts, (time.perf_counter() - t0) / iterations


def profile_train(cfg: C.TrainConfig, iterations: int, trace_dir: str,
                  runs: int = 1) -> dict:
    """One traced call of `iterate` (`iterations` iterations of `runs` vmapped runs, compiled and
    warmed first), summarised by `fac_jax.trace.summarize_trace` with the program's HLO (GPU
    seconds per part of an iteration; the HLO is kept in `trace_dir` as program.hlo.txt.gz);
    plus the same config with one gradient update per iteration, so the cost of one update
    and of everything else per iteration (all runs together) follow from the two timings;
    and the update's roofline (`update_cost`) against the measured time."""
    import gzip
    import os

    if runs < 1 or iterations < 1:
        raise ValueError(f"runs and iterations must be >= 1, got {runs}, {iterations}")
    cfg = _steady(cfg)
    out = {"task": cfg.task, "obs_type": cfg.obs_type, "num_envs": cfg.num_envs, "runs": runs,
           "iterations": iterations, "device": str(jax.devices()[0].device_kind)}
    hi, lo = cfg.agent.utd, 1.0 / cfg.num_envs
    _, compiled, ts, _ = _compiled(_steady(cfg, utd=hi), runs, iterations)
    ts = _warm(compiled, ts, cfg)
    jax.block_until_ready(ts)
    hlo = compiled.as_text()
    os.makedirs(trace_dir, exist_ok=True)
    with gzip.open(os.path.join(trace_dir, "program.hlo.txt.gz"), "wt") as f:
        f.write(hlo)
    t0 = time.perf_counter()
    with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
        ts, m = compiled(ts)
        jax.block_until_ready(m)
    out["trace"] = summarize_trace(trace_dir, time.perf_counter() - t0, hlo_text=hlo)
    _, t_hi = _time_call(compiled, ts, iterations)  # untraced
    del ts, m, compiled  # free the first program's buffers (16 pixel runs need ~16 GiB each)
    _, compiled, ts, _ = _compiled(_steady(cfg, utd=lo), runs, iterations)
    _, t_lo = _time_call(compiled, _warm(compiled, ts, cfg), iterations)
    u_hi = round(hi * cfg.num_envs)
    per_update = (t_hi - t_lo) / max(u_hi - 1, 1)
    out |= {"s_per_iteration": t_hi, "updates_per_iteration": u_hi,
            "s_per_update": per_update, "update_fraction": u_hi * per_update / t_hi,
            "s_per_iteration_without_updates": t_hi - u_hi * per_update,
            "s_for_100k_frames": t_hi * 100_000 / (cfg.num_envs * cfg.action_repeat)}
    out["runs_of_100k_frames_per_hour"] = runs * 3600 / out["s_for_100k_frames"]
    if "s_by_part" in out["trace"]:
        out["gpu_s_per_iteration_by_part"] = {k: v / iterations
                                              for k, v in out["trace"]["s_by_part"].items()}
    out |= update_cost(cfg)  # one run's update: `runs` of them share each update step
    work = runs * out["update_gflop"] * 1e9 / max(per_update, 1e-12)
    out |= {"update_tflop_s": work / 1e12,
            "update_gb_s": runs * out["update_gbytes"] / max(per_update, 1e-12)}
    if "bound_s_per_update" in out:
        out["update_fraction_of_bound"] = runs * out["bound_s_per_update"] / per_update
    return out
