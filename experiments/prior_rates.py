"""Success rates of policy priors on our envs, as training acts (its action repeat, the task's
horizon): `episodes` random resets rolled in parallel, the prior in the jitted loop, each rate
with its Wilson 95% interval (`priors.rates.success_rate`). Prints one JSON line per (task,
prior), then a markdown table (tasks x priors); `--out FILE` also appends the JSON lines there.

    python -m experiments.prior_rates                      # the paper's expert corruptions
    python -m experiments.prior_rates --policies weak --episodes 200 --impl warp
"""

from __future__ import annotations

import argparse
import datetime
import json

import mjx_envs
import priors
from priors.rates import ACTION_REPEAT, success_rate

PAPER_POLICIES = ("expert", "expert+discretize", "expert+uniform(0.2)", "expert+uniform(0.5)",
                  "expert+invert(0.2)", "expert+invert(0.5)")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.TASKS))
    p.add_argument("--policies", nargs="+", default=list(PAPER_POLICIES))
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--action-repeat", type=int, default=ACTION_REPEAT)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--impl", default=None)
    p.add_argument("--out", default=None, help="append the JSON lines to this file too")
    a = p.parse_args(argv)
    tasks = [mjx_envs.canonical_task(t) for t in a.tasks]  # bad input fails before any compile
    for t in tasks:
        for spec in a.policies:
            priors.make_policy(spec, t)
    if a.episodes < 1 or a.action_repeat < 1:
        p.error("--episodes and --action-repeat must be >= 1")
    rates = {}
    for t in tasks:
        for spec in a.policies:
            r = {"task": t, "policy": spec} | success_rate(
                t, spec, a.episodes, seed=a.seed, impl=a.impl, action_repeat=a.action_repeat)
            r["date"] = datetime.date.today().isoformat()
            rates[t, spec] = r
            print(json.dumps(r), flush=True)
            if a.out:
                with open(a.out, "a") as f:
                    f.write(json.dumps(r) + "\n")
    print("| task | " + " | ".join(a.policies) + " |")
    print("|---" * (len(a.policies) + 1) + "|")
    for t in tasks:
        print(f"| {t} | " + " | ".join(
            "{:.2f} [{:.2f}, {:.2f}]".format(rates[t, s]["rate"], *rates[t, s]["ci95"])
            for s in a.policies) + " |")


if __name__ == "__main__":
    main()
