"""Calibrating the `weak` policy prior (`priors.weak`): per task, the success rate of
`expert+discretize+uniform(p)` alone over random resets at each level p of a grid (all levels
one batched program, the same resets for every level; p = 1 is uniform random actions, always
measured, never chosen), then p_task = the smallest level whose rate is at most the target (the
paper's rate, App. Tab. 2; `priors.weak.OTHER_TARGET` on MT10's other tasks) plus `--tolerance`;
where random actions alone succeed more often than the target (the task is that easy on this
arm), at most random's rate plus the tolerance; where no level is within that, the level of the
lowest rate (`within_bound: false`). That level's rate is measured again on other resets
(`--check-episodes`, another seed: the rate reported, free of the choice's selection bias).
Writes the record after each task, so a stopped run resumes.

    python -m priors.calibrate                            # every task -> weights/weak.json
    python -m priors.calibrate --tasks hammer --out weak-hammer.json --episodes 20
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import time

import jax
import jax.numpy as jnp
import numpy as np

import mjx_envs

from priors import weights_path
from priors.rollouts import prior_rollout
from priors.specs import make_policy
from priors.weak import FAMILY, TABLE, family_spec, load_table, target_rate

LEVELS = tuple(round(0.3 + 0.05 * i, 2) for i in range(15))  # 0.3, 0.35, ..., 1.0


def level_rates(task: str, levels, episodes: int, seed: int, impl: str | None = None):
    """Success rate of `family_spec(p)` on `task` for each p in `levels` (one program)."""
    run = prior_rollout(task, family_spec(levels[0]), episodes, impl=impl, runs=len(levels))
    params = jax.tree.map(lambda *x: jnp.stack(x),
                          *[make_policy(family_spec(p), task).params for p in levels])
    keys = jnp.stack([jax.random.key(seed)] * len(levels))  # the same resets for every level
    won = np.asarray(jax.device_get(jax.jit(run)(keys, params))[0])
    return [float(w.mean()) for w in won], run.impl


def choose(levels, rates, target: float, tolerance: float) -> tuple[float, bool]:
    """(level, within): the smallest level below 1 whose rate <= max(target, random's rate) +
    tolerance (`levels` end at 1, random actions, a reference and never the choice); where
    none is, the level below 1 of the lowest rate, with within=False."""
    bound = max(target, rates[-1]) + tolerance
    for p, r in zip(levels[:-1], rates[:-1]):
        if r <= bound:
            return p, True
    return levels[int(np.argmin(rates[:-1]))], False


def calibrate(task, target, *, levels=LEVELS, episodes=50, check_episodes=100, tolerance=0.05,
              seed=0, impl=None) -> dict:
    """One task's record: the chosen level, its re-measured rate, every level's search rate."""
    t0 = time.perf_counter()
    rates, impl = level_rates(task, levels, episodes, seed, impl)
    p, within = choose(levels, rates, target, tolerance)
    (check,), _ = level_rates(task, (p,), check_episodes, seed + 1, impl)
    return {"p": p, "spec": family_spec(p), "target": target, "rate": check,
            "rate_episodes": check_episodes, "random_rate": rates[-1], "within_bound": within,
            "search": dict(zip(map(str, levels), rates)), "search_episodes": episodes,
            "impl": impl, "wall_s": time.perf_counter() - t0}


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=os.path.dirname(__file__)).stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=list(mjx_envs.TASKS))
    ap.add_argument("--target", type=float, default=None, help="one target rate for every task "
                    "(default: the paper's per task, priors.weak.OTHER_TARGET where it has none)")
    ap.add_argument("--levels", type=float, nargs="+", default=list(LEVELS),
                    help="increasing, ending at 1 (random actions: the reference)")
    ap.add_argument("--episodes", type=int, default=50, help="resets per level in the search")
    ap.add_argument("--check-episodes", type=int, default=100)
    ap.add_argument("--tolerance", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--impl", default=None)
    ap.add_argument("--out", default=weights_path(TABLE))
    ap.add_argument("--redo", action="store_true", help="recalibrate tasks already in --out")
    a = ap.parse_args(argv)
    tasks = [mjx_envs.canonical_task(t) for t in a.tasks]  # bad input fails before any compile
    if a.target is not None and not 0 <= a.target <= 1:
        ap.error(f"--target must be a rate in [0, 1], got {a.target}")
    if sorted(a.levels) != list(a.levels) or not all(0 <= p <= 1 for p in a.levels) \
            or a.levels[-1] != 1 or len(a.levels) < 2:
        ap.error("--levels must be two or more increasing probabilities in [0, 1], ending at 1 "
                 "(random actions)")
    record = load_table(a.out) if os.path.isfile(a.out) else {"tasks": {}}
    record.update({"family": FAMILY.replace("{p:g}", "p"), "levels": list(a.levels), "rule": (
        f"smallest level below 1 whose success over {a.episodes} resets <= max(target, random's)"
        f" + {a.tolerance:g}; rate: that level over {a.check_episodes} other resets")})
    for t in tasks:
        if t in record["tasks"] and not a.redo:
            continue
        target = target_rate(t) if a.target is None else a.target
        r = calibrate(t, target, levels=tuple(a.levels), episodes=a.episodes,
                      check_episodes=a.check_episodes, tolerance=a.tolerance, seed=a.seed,
                      impl=a.impl)
        record["tasks"][t] = r | {"commit": _commit(),
                                  "date": datetime.date.today().isoformat()}
        print(json.dumps({"task": t} | r), flush=True)
        with open(a.out, "w") as f:
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    main()
