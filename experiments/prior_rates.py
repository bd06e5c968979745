"""Success rates of policy priors on our envs: `episodes` random resets rolled in parallel for
the task's horizon, the prior in the jitted loop. Prints one JSON line per (task, prior), then
a markdown table (tasks x priors).

    python -m experiments.prior_rates                      # the paper's expert corruptions
    python -m experiments.prior_rates --policies expert distilled:distilled.msgpack
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp

import mjx_envs
import priors


def prior_success_rate(task: str, policy: str = "expert", episodes: int = 50, seed: int = 0,
                       impl: str | None = None) -> dict:
    prior = priors.make_policy(policy, task)
    venv = mjx_envs.make_vec(task, episodes, action_repeat=1, impl=impl)
    tid = mjx_envs.task_id(task)

    def rollout(key):
        k_reset, k_run = jax.random.split(key)
        s = venv.reset(k_reset)
        inp = priors.prior_input(s.obs, tid)
        carry = priors.init_carry(prior, inp)

        def body(c, k):
            s, carry, won, dist = c
            a, carry = priors.act(prior, priors.prior_input(s.obs, tid), carry, k)
            s = venv.step(s, a)
            return (s, carry, jnp.maximum(won, s.metrics["success"]),
                    s.metrics["obj_to_target"]), None

        init = (s, carry, jnp.zeros(episodes), jnp.zeros(episodes))
        (s, _, won, dist), _ = jax.lax.scan(body, init,
                                            jax.random.split(k_run, venv.horizon))
        return won, dist

    t0 = time.perf_counter()
    won, dist = jax.jit(rollout)(jax.random.key(seed))
    won = jax.device_get(won)
    return {"task": mjx_envs.canonical_task(task), "policy": prior.name, "episodes": episodes,
            "success_rate": float(won.mean()), "impl": venv.task_env.impl,
            "final_obj_to_target_failed": [round(float(d), 3) for d, w in zip(dist, won) if not w],
            "wall_s": time.perf_counter() - t0}


PAPER_POLICIES = ("expert", "expert+discretize", "expert+uniform(0.2)", "expert+uniform(0.5)",
                  "expert+invert(0.2)", "expert+invert(0.5)")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.TASKS))
    p.add_argument("--policies", nargs="+", default=list(PAPER_POLICIES))
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--impl", default=None)
    a = p.parse_args(argv)
    for spec in a.policies:  # bad specs fail here, before any compile
        priors.make_policy(spec)
    rates = {}
    for t in a.tasks:
        for spec in a.policies:
            r = prior_success_rate(t, spec, a.episodes, impl=a.impl)
            rates[t, spec] = r["success_rate"]
            print(json.dumps({k: v for k, v in r.items() if k != "final_obj_to_target_failed"}),
                  flush=True)
    names = [s.split(":")[0] for s in a.policies]
    print("| task | " + " | ".join(names) + " |")
    print("|---" * (len(names) + 1) + "|")
    for t in a.tasks:
        print(f"| {t} | " + " | ".join(f"{rates[t, s]:.2f}" for s in a.policies) + " |")


if __name__ == "__main__":
    main()
