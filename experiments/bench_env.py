"""Env throughput: env steps/s of a jitted `lax.scan` over a vectorized env, zero-order random
actions, compile time measured apart. Used by `fac bench env`."""

from __future__ import annotations

import time

import jax

import mjx_envs


def bench_env(task: str, num_envs: int, *, impl: str | None = None, obs: str = "state",
              steps: int = 20, action_repeat: int = 1, profile: str | None = None) -> dict:
    """One env step = one Meta-World step (5 physics substeps). With action_repeat=1 every env
    step of a pixel env renders a frame (the worst case; training renders every 2nd).
    `profile`: a directory; one more timed rollout is traced there (jax.profiler) and the
    result gains `trace`: GPU time per kernel category (sim, render, xla)."""
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    env = mjx_envs.make_vec(task, num_envs, obs=obs, impl=impl, action_repeat=action_repeat)
    reset, step, batch = env.reset, env.step, (num_envs,)

    def rollout(state, key):
        def body(s, k):
            a = jax.random.uniform(k, batch + (4,), minval=-1.0, maxval=1.0)
            return step(s, a), s.metrics["success"].mean()
        return jax.lax.scan(body, state, jax.random.split(key, steps))

    run = jax.jit(rollout)
    state = jax.jit(reset)(jax.random.key(0))
    t0 = time.perf_counter()
    compiled = run.lower(state, jax.random.key(1)).compile()
    compile_s = time.perf_counter() - t0
    out = compiled(state, jax.random.key(1))
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    out = compiled(out[0], jax.random.key(2))
    jax.block_until_ready(out)
    run_s = time.perf_counter() - t0
    n = num_envs * action_repeat
    extra = {}
    if profile:
        from experiments.bench_train import summarize_trace
        t0 = time.perf_counter()
        with jax.profiler.trace(profile, create_perfetto_trace=True):
            jax.block_until_ready(compiled(out[0], jax.random.key(3)))
        extra["trace"] = summarize_trace(profile, time.perf_counter() - t0)
    return extra | {"task": mjx_envs.canonical_task(task), "num_envs": num_envs, "obs": obs,
            "impl": env.task_env.impl, "action_repeat": action_repeat,
            "env_steps_per_s": n * steps / run_s, "compile_s": compile_s, "timed_steps": steps,
            "device": str(jax.devices()[0]), "backend": jax.default_backend()}
