"""`fac demo`: vectorized envs driven by Meta-World's own scripted policy (numpy, on the
host; the one a task's registry entry names), reporting success rate and env steps/s."""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

import mjx_envs
from priors.rates import rate_record


def scripted_policy(task: str):
    """Meta-World's scripted expert for `task`, the one its registry entry names (reads our
    39-float observations)."""
    from metaworld import policies

    return getattr(policies, mjx_envs.task_entry(task).policy)()


def scripted_success_rate(task: str, episodes: int, seed: int = 0,
                          impl: str | None = None, noise: float = 0.0) -> dict:
    """How often, over `episodes` random resets (batched, the task's horizon, action repeat 1),
    Meta-World's numpy scripted policy, fed our observations row by row on the host, reaches
    success at some step: `priors.rates.rate_record` ({"rate", "ci95", "episodes"}). `noise`:
    std of N(0, noise) added to every action (then clipped), as in Meta-World's noisy
    scripted-policy tests."""
    env = mjx_envs.make(task, impl=impl, max_worlds=episodes)
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    policy = scripted_policy(task)
    rng = np.random.default_rng(seed)
    s = reset(jax.random.split(jax.random.key(seed), episodes))
    ok = np.zeros(episodes, bool)
    for _ in range(env.horizon):
        obs = np.asarray(s.obs, np.float64)
        a = np.stack([policy.get_action(o) for o in obs])
        a = np.clip(a + noise * rng.standard_normal(a.shape), -1.0, 1.0)
        s = step(s, jnp.asarray(a, jnp.float32))
        ok |= np.asarray(s.metrics["success"]) > 0
        if ok.all():
            break
    return rate_record(ok)


def sawyer_success_rate(task: str, episodes: int, seed: int = 0, noise: float = 0.0,
                        horizon: int | None = None) -> dict:
    """The same measurement on Meta-World's own Sawyer env (`mjx_envs.sawyer`, C MuJoCo):
    `episodes` resets of one seeded env, success at any step within `horizon` env steps
    (default: our port's), as `rate_record`."""
    from mjx_envs.sawyer import make_metaworld_env

    env = make_metaworld_env(task, seed=seed, horizon=horizon)
    policy = scripted_policy(task)
    rng = np.random.default_rng(seed)
    ok = np.zeros(episodes, bool)
    for i in range(episodes):
        obs, _ = env.reset()
        for _ in range(env.max_path_length):
            a = policy.get_action(obs)
            a = np.clip(a + noise * rng.standard_normal(a.shape), -1.0, 1.0)
            obs, _, _, truncated, info = env.step(a.astype(np.float32))
            ok[i] = info["success"] > 0
            if ok[i] or truncated:
                break
    return rate_record(ok)


def scripted_demo(task: str = "drawer-close", num_envs: int = 4, episodes: int = 1) -> dict:
    """Meta-World's scripted policy of `task` on `num_envs` of our envs for `episodes`
    episodes: success rate, env steps/s, compile time."""
    venv = mjx_envs.make_vec(task, num_envs, obs_type="state", action_repeat=1)
    policy = scripted_policy(task)
    reset, step = jax.jit(venv.reset), jax.jit(venv.step)
    s = reset(jax.random.key(0))
    t0 = time.perf_counter()
    s = step(s, jnp.zeros((num_envs, mjx_envs.ACTION_SIZE)))
    jax.block_until_ready(s)
    compile_s = time.perf_counter() - t0
    success = np.zeros(num_envs)
    t0 = time.perf_counter()
    n_steps = 0
    for _ in range(episodes * venv.horizon - 1):
        obs = np.asarray(s.obs, np.float64)
        a = np.stack([policy.get_action(o) for o in obs]).astype(np.float32)
        s = step(s, jnp.asarray(a))
        success = np.maximum(success, np.asarray(s.metrics["success"]))
        n_steps += num_envs
    jax.block_until_ready(s)
    return {"task": venv.task_env.spec.name, "num_envs": num_envs, "success_rate":
            float(success.mean()), "env_steps_per_s": n_steps / (time.perf_counter() - t0),
            "compile_s": compile_s, "device": str(jax.devices()[0])}
