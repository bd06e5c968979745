"""Success rates over N random resets on our Franka tasks: Meta-World's own numpy scripted
policy fed our observations (clean, and with N(0, 0.1) action noise), and our JAX `expert`
prior, next to Meta-World's thresholds and, with --sawyer, the same policy measured on
Meta-World's Sawyer (`mjx_envs.sawyer`, same horizon, same resets count); each rate with its
Wilson 95% interval (`priors.rates`).

    python -m experiments.scripted_rates --episodes 50
    python -m experiments.scripted_rates --episodes 50 --impl cpu --tasks mt10 --sawyer
"""

from __future__ import annotations

import argparse
import json
import time

import mjx_envs
from fac_jax.demo import sawyer_success_rate, scripted_success_rate
from priors.rates import success_rate

# Meta-World's own test thresholds for its Sawyer tasks (no noise), from METAWORLD.md; the MT10
# additions have none there: --sawyer measures them.
METAWORLD_SAWYER = {"drawer-open": 0.99, "drawer-close": 0.99, "button-press-topdown": 0.95,
                    "window-close": 0.98, "door-open": 0.94, "door-unlock": 1.0, "hammer": 1.0,
                    "bin-picking": 0.98}
NOISE = 0.1  # Meta-World's noisy scripted-policy tests add N(0, 0.1) to the actions


def _rate(name: str, record: dict) -> dict:
    """One rate's columns: the rate and its Wilson 95% interval."""
    return {name: record["rate"], f"{name}_ci95": record["ci95"]}


def row(task: str, episodes: int, seed: int, impl: str | None, sawyer: bool) -> dict:
    """One task's rates, each over `episodes` resets at action repeat 1 (Meta-World's)."""
    t0 = time.perf_counter()
    out = {"task": task, "episodes": episodes}
    out |= _rate("metaworld_policy", scripted_success_rate(task, episodes, seed=seed, impl=impl))
    out |= _rate("metaworld_policy_noise", scripted_success_rate(task, episodes, seed=seed,
                                                                 impl=impl, noise=NOISE))
    expert = success_rate(task, "expert", episodes, seed=seed, impl=impl, action_repeat=1)
    out |= {"impl": expert["impl"]} | _rate("jax_expert", expert)
    out["metaworld_sawyer_threshold"] = METAWORLD_SAWYER.get(task)
    if sawyer:
        out |= _rate("sawyer", sawyer_success_rate(task, episodes, seed=seed))
        out |= _rate("sawyer_noise", sawyer_success_rate(task, episodes, seed=seed, noise=NOISE))
    return out | {"wall_s": round(time.perf_counter() - t0, 1)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--tasks", nargs="*", default=list(mjx_envs.TASKS),
                   help="task names or sets (mt10, paper)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--impl", choices=mjx_envs.IMPLS, default=None,
                   help="physics backend (default: mjx_envs.default_impl())")
    p.add_argument("--sawyer", action="store_true",
                   help="also measure the policy on Meta-World's Sawyer (C MuJoCo, host)")
    args = p.parse_args()
    for task in mjx_envs.expand_tasks(args.tasks):
        print(json.dumps(row(task, args.episodes, args.seed, args.impl, args.sawyer)),
              flush=True)


if __name__ == "__main__":
    main()
