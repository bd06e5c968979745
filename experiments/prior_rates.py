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

import mjx_envs
import priors
from priors.rollouts import prior_rollout


def prior_success_rate(task: str, policy: str = "expert", episodes: int = 50, seed: int = 0,
                       impl: str | None = None) -> dict:
    rollout = prior_rollout(task, policy, episodes, impl=impl)
    t0 = time.perf_counter()
    won, _, dist = jax.device_get(jax.jit(rollout)(jax.random.key(seed)))
    return {"task": mjx_envs.canonical_task(task), "policy": rollout.name, "episodes": episodes,
            "success_rate": float(won.mean()), "impl": rollout.impl,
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
