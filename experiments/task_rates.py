"""Batched success rates over N random resets, for Meta-World's numpy scripted policy and for our
JAX expert (priors/experts.py), each run for the task's horizon; an episode counts as a success
if the success flag is raised at any step.

    python -m experiments.task_rates --tasks button-press-topdown --episodes 50
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

import mjx_envs
from experiments.demo import scripted_policy


def _batched(task: str, episodes: int):
    env = mjx_envs.make(task, max_worlds=episodes)
    return env, jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))


def scripted_rate_batched(task: str, episodes: int, seed: int = 0, env_fns=None) -> float:
    """Meta-World's scripted policy (numpy, per row on the host) over `episodes` resets."""
    env, reset, step = env_fns or _batched(task, episodes)
    policy = scripted_policy(task)
    s = reset(jax.random.split(jax.random.key(seed), episodes))
    ok = np.zeros(episodes, bool)
    for _ in range(env.horizon):
        obs = np.asarray(s.obs, np.float64)
        a = np.stack([policy.get_action(o) for o in obs]).astype(np.float32)
        s = step(s, jnp.asarray(a))
        ok |= np.asarray(s.metrics["success"]) > 0
        if ok.all():
            break
    return float(ok.mean())


def expert_rate_batched(task: str, episodes: int, seed: int = 0, env_fns=None) -> float:
    """Our JAX expert (EXPERTS[task]) over `episodes` resets, rolled out in one jitted scan."""
    from priors.experts import EXPERTS

    env, reset, _ = env_fns or _batched(task, episodes)
    expert = EXPERTS[task]
    vstep = jax.vmap(env.step)

    @jax.jit
    def roll(s):
        def body(carry, _):
            s, ok = carry
            s = vstep(s, jnp.clip(expert(s.obs), -1.0, 1.0))
            return (s, ok | (s.metrics["success"] > 0)), None
        (s, ok), _ = jax.lax.scan(body, (s, jnp.zeros(episodes, bool)), None, env.horizon)
        return ok

    s = reset(jax.random.split(jax.random.key(seed), episodes))
    return float(np.asarray(roll(s)).mean())


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=50)
    new = ("button-press-topdown", "window-close", "door-open", "door-unlock", "hammer",
           "bin-picking")
    p.add_argument("--tasks", nargs="*", default=[t for t in new if t in mjx_envs.TASKS])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--which", choices=("both", "scripted", "expert"), default="both")
    args = p.parse_args()
    for task in args.tasks:
        fns = _batched(task, args.episodes)
        out = {"task": task, "episodes": args.episodes}
        t0 = time.perf_counter()
        if args.which in ("both", "scripted"):
            out["metaworld_scripted"] = scripted_rate_batched(task, args.episodes, args.seed, fns)
        if args.which in ("both", "expert"):
            out["jax_expert"] = expert_rate_batched(task, args.episodes, args.seed, fns)
        out["seconds"] = round(time.perf_counter() - t0, 1)
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
