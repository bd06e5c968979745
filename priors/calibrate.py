"""Calibrating the `weak` policy prior (`priors.weak`): per task, the success rate of
`expert+discretize+uniform(p)` alone over random resets at each level p of a grid, acting as
training acts (`--action-repeat`, default the training's 2; the engine of `--impl`), all levels
one batched program on the same resets (p = 1 is uniform random actions, always measured, never
chosen). With bound = max(target, random's rate) + `--tolerance` (the target is the paper's
rate, App. Tab. 2; `priors.weak.OTHER_TARGET` on MT10's other tasks), p_task is the smallest
level from which every level up to random stays within the bound (so one lucky level of a
non-monotonic search is not picked); where none does, the level of the lowest rate
(`within_bound: false`). That level is measured again on other resets (`--check-episodes`,
another seed, free of the search's selection bias) with a Wilson 95% interval; while the
interval lies wholly above the bound, the next level is checked instead. Writes the record
after each task, so a stopped run resumes.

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

import numpy as np

import mjx_envs

from priors import weights_path
from priors.rates import ACTION_REPEAT, batched_rates, wilson_interval
from priors.weak import FAMILY, TABLE, family_spec, load_table, target_rate

LEVELS = (0.0, 0.1, 0.2) + tuple(round(0.3 + 0.05 * i, 2) for i in range(15))  # ..., 0.95, 1


def level_rates(task: str, levels, episodes: int, seed: int, impl: str | None = None,
                action_repeat: int = ACTION_REPEAT):
    """Success rate of `family_spec(p)` on `task` for each p in `levels` (one program)."""
    return batched_rates(task, [family_spec(p) for p in levels], episodes, seed, impl=impl,
                         action_repeat=action_repeat)


def choose(levels, rates, target: float, tolerance: float) -> tuple[float, bool]:
    """(level, within): the smallest level below 1 from which every level below 1 has a rate
    <= max(target, random's rate) + tolerance (`levels` end at 1, random actions, a reference
    and never the choice); where none is, the level below 1 of the lowest rate, within=False."""
    bound = max(target, rates[-1]) + tolerance
    inner = list(zip(levels[:-1], rates[:-1]))
    for i, (p, _) in enumerate(inner):
        if all(r <= bound for _, r in inner[i:]):
            return p, True
    return levels[int(np.argmin(rates[:-1]))], False


def check(task, levels, p, bound, episodes, seed, impl, action_repeat) -> list[dict]:
    """Level p's rate on other resets with its Wilson 95% interval; while the interval lies
    wholly above `bound`, the next level's too (never random's): the checks in order, the
    last one the level kept."""
    out, i = [], list(levels).index(p)
    while True:
        (rate,), _ = level_rates(task, (levels[i],), episodes, seed, impl, action_repeat)
        lo, hi = wilson_interval(round(rate * episodes), episodes)
        out.append({"p": levels[i], "rate": rate, "ci95": [lo, hi]})
        if lo <= bound or i + 1 >= len(levels) - 1:
            return out
        i += 1


def calibrate(task, target, *, levels=LEVELS, episodes=100, check_episodes=200,
              tolerance=0.05, seed=0, impl=None, action_repeat=ACTION_REPEAT) -> dict:
    """One task's record: the chosen level, its re-measured rate and interval, every level's
    search rate."""
    t0 = time.perf_counter()
    rates, impl = level_rates(task, levels, episodes, seed, impl, action_repeat)
    p, within = choose(levels, rates, target, tolerance)
    bound = max(target, rates[-1]) + tolerance
    checks = check(task, levels, p, bound, check_episodes, seed + 1, impl, action_repeat)
    kept = checks[-1]
    return {"p": kept["p"], "spec": family_spec(kept["p"]), "target": target, "bound": bound,
            "rate": kept["rate"], "rate_ci95": kept["ci95"], "rate_episodes": check_episodes,
            "checks": checks, "random_rate": rates[-1], "within_bound": within,
            "search": dict(zip(map(str, levels), rates)), "search_episodes": episodes,
            "action_repeat": action_repeat, "impl": impl,
            "wall_s": time.perf_counter() - t0}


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
    ap.add_argument("--episodes", type=int, default=100, help="resets per level in the search")
    ap.add_argument("--check-episodes", type=int, default=200)
    ap.add_argument("--action-repeat", type=int, default=ACTION_REPEAT,
                    help="as training acts (fac_jax.TrainConfig's action_repeat)")
    ap.add_argument("--tolerance", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--impl", default=None)
    ap.add_argument("--out", default=weights_path(TABLE))
    ap.add_argument("--redo", action="store_true", help="recalibrate tasks already in --out")
    a = ap.parse_args(argv)
    tasks = [mjx_envs.canonical_task(t) for t in a.tasks]  # bad input fails before any compile
    if a.target is not None and not 0 <= a.target <= 1:
        ap.error(f"--target must be a rate in [0, 1], got {a.target}")
    if a.action_repeat < 1:
        ap.error(f"--action-repeat must be >= 1, got {a.action_repeat}")
    if sorted(a.levels) != list(a.levels) or not all(0 <= p <= 1 for p in a.levels) \
            or a.levels[-1] != 1 or len(a.levels) < 2:
        ap.error("--levels must be two or more increasing probabilities in [0, 1], ending at 1 "
                 "(random actions)")
    record = load_table(a.out) if os.path.isfile(a.out) else {"tasks": {}}
    record.update({"family": FAMILY.replace("{p:g}", "p"), "levels": list(a.levels), "rule": (
        f"smallest level below 1 from which every level's success over {a.episodes} resets "
        f"<= bound = max(target, random's) + {a.tolerance:g}; rate: that level over "
        f"{a.check_episodes} other resets (Wilson 95% interval), the next level's while the "
        f"interval lies above the bound; action repeat {a.action_repeat}")})
    for t in tasks:
        if t in record["tasks"] and not a.redo:
            continue
        target = target_rate(t) if a.target is None else a.target
        r = calibrate(t, target, levels=tuple(a.levels), episodes=a.episodes,
                      check_episodes=a.check_episodes, tolerance=a.tolerance, seed=a.seed,
                      impl=a.impl, action_repeat=a.action_repeat)
        record["tasks"][t] = r | {"commit": _commit(),
                                  "date": datetime.date.today().isoformat()}
        print(json.dumps({"task": t} | r), flush=True)
        with open(a.out, "w") as f:
            json.dump(record, f, indent=1)


if __name__ == "__main__":
    main()
