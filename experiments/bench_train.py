"""End-to-end training throughput: `make_train`'s jitted `run` (env steps, priors, replay,
gradient updates), vmapped over `runs` seeds as a sweep would run them. Compile time measured
apart. Used by `fac bench train`; prints one JSON line per runs count."""

from __future__ import annotations

import dataclasses
import time

import jax

from fac_jax import config as C
from fac_jax.train import make_train


def bench_train(cfg: C.TrainConfig, runs: int = 1, iterations: int = 50) -> dict:
    """Times `iterations` iterations of all envs (after the seed frames, so every iteration
    does its gradient updates) for `runs` vmapped runs."""
    if runs < 1 or iterations < 1:
        raise ValueError(f"runs and iterations must be >= 1, got {runs}, {iterations}")
    cfg = dataclasses.replace(cfg, seed_frames=0)  # time the steady state: updates every step
    C.validate(cfg)
    init, run, _ = make_train(cfg, num_runs=runs)
    keys = jax.random.split(jax.random.key(cfg.seed), runs)
    if runs > 1:
        init_j = jax.jit(jax.vmap(init))
        run_j = jax.jit(jax.vmap(lambda ts: run(ts, iterations)))
    else:
        init_j = jax.jit(lambda k: init(k[0]))
        run_j = jax.jit(lambda ts: run(ts, iterations))
    ts = init_j(keys)
    t0 = time.perf_counter()
    compiled = run_j.lower(ts).compile()
    compile_s = time.perf_counter() - t0
    ts, _ = compiled(ts)  # warm: fills the replay past the n-step minimum
    jax.block_until_ready(ts)
    t0 = time.perf_counter()
    ts, m = compiled(ts)
    jax.block_until_ready(m)
    run_s = time.perf_counter() - t0
    frames = runs * iterations * cfg.num_envs * cfg.action_repeat
    updates = runs * iterations * int(round(cfg.agent.utd * cfg.num_envs))
    per_run_fps = frames / runs / run_s
    return {"task": cfg.task, "obs": cfg.obs, "num_envs": cfg.num_envs, "runs": runs,
            "hidden_dim": cfg.agent.hidden_dim, "batch_size": cfg.agent.batch_size,
            "frames_per_s": frames / run_s, "updates_per_s": updates / run_s,
            "runs_of_100k_frames_per_hour": 3600 * per_run_fps * runs / 100_000,
            "compile_s": compile_s, "timed_iterations": iterations,
            "device": str(jax.devices()[0].device_kind), "backend": jax.default_backend()}
