"""Success rates over N random resets on our Franka tasks: Meta-World's own numpy scripted
policy fed our observations, and our JAX `expert` prior, next to Meta-World's thresholds.

    python -m experiments.scripted_rates --episodes 50
"""

from __future__ import annotations

import argparse
import json
import time

import mjx_envs
from fac_jax.demo import POLICIES, scripted_success_rate
from experiments.prior_rates import prior_success_rate

# Meta-World's own test thresholds for its Sawyer tasks (no noise), from METAWORLD.md.
METAWORLD_SAWYER = {"drawer-open": 0.99, "drawer-close": 0.99, "button-press-topdown": 0.95,
                    "window-close": 0.98, "door-open": 0.94, "door-unlock": 1.0, "hammer": 1.0,
                    "bin-picking": 0.98}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--tasks", nargs="*", default=[t for t in POLICIES if t in mjx_envs.TASKS])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--impl", choices=mjx_envs.IMPLS, default=None,
                   help="physics backend (default: mjx_envs.default_impl())")
    args = p.parse_args()
    for task in args.tasks:
        t0 = time.perf_counter()
        rate = scripted_success_rate(task, args.episodes, seed=args.seed, impl=args.impl)
        expert = prior_success_rate(task, "expert", args.episodes, seed=args.seed,
                                    impl=args.impl)
        print(json.dumps({"task": task, "impl": expert["impl"], "episodes": args.episodes,
                          "wall_s": round(time.perf_counter() - t0, 1), "metaworld_policy": rate,
                          "jax_expert": expert["success_rate"],
                          "metaworld_sawyer": METAWORLD_SAWYER.get(task)}), flush=True)


if __name__ == "__main__":
    main()
