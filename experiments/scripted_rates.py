"""Success rate of Meta-World's own scripted policies on our Franka tasks over N random resets.

    python -m experiments.scripted_rates --episodes 50
"""

from __future__ import annotations

import argparse
import json

from experiments.demo import POLICIES, scripted_success_rate

# Meta-World's own test thresholds for its Sawyer tasks (no noise), from METAWORLD.md.
METAWORLD_SAWYER = {"drawer-open": 0.99, "drawer-close": 0.99}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--tasks", nargs="*", default=list(POLICIES))
    args = p.parse_args()
    for task in args.tasks:
        rate = scripted_success_rate(task, args.episodes, seed=1)
        print(json.dumps({"task": task, "episodes": args.episodes, "success_rate": rate,
                          "metaworld_sawyer": METAWORLD_SAWYER.get(task)}), flush=True)


if __name__ == "__main__":
    main()
