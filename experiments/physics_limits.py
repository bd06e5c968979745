"""How close each task's physics comes to its buffer and solver limits, per backend.

MuJoCo's C engine (`impl="cpu"`) sizes its buffers per step, so its counts are the true peaks:
contacts, constraint rows (nefc) and solver iterations, over episodes of the clean expert, a
noisy expert (half its actions random) and random actions. Warp has fixed buffers (contacts for
all worlds, njmax rows per world) and flags what it dropped or cut short (`overflow` bits);
it runs the same policies and we report which flags were raised and how often.

    python -m experiments.physics_limits --episodes 16          # one JSON line per task
    python -m experiments.physics_limits --impls cpu --more-iterations 50   # does the limit matter?
"""

from __future__ import annotations

import argparse
import json

import jax
import numpy as np

import mjx_envs
from priors.rollouts import prior_rollout

POLICIES = ("expert", "expert+uniform(0.5)", "expert+uniform(1)")
# mujoco_warp's OverflowType bits that we report (types.py in mujoco_warp)
WARP_FLAGS = {"nefc": 1 << 0, "broadphase": 1 << 2, "narrowphase": 1 << 3,
              "solver_iterations": 1 << 9, "ls_iterations": 1 << 10}


def cpu_peaks(task: str, episodes: int, seed: int = 0, solver_iterations: int | None = None
              ) -> dict:
    """Peak contacts, constraint rows and solver iterations on the C engine, and the share of
    steps whose solver hit its iteration limit, per policy (with the scene's iteration limit
    or `solver_iterations`)."""
    env = mjx_envs.make(task, impl="cpu", solver_iterations=solver_iterations)
    limit = int(env.mj_model.opt.iterations)
    out = {}
    for policy in POLICIES:
        roll = prior_rollout(task, policy, episodes, impl="cpu", solver_iterations=limit,
                             record=lambda s: (s.data.ncon, s.data.nefc, s.data.solver_niter))
        won, _, _, (ncon, nefc, niter) = jax.device_get(jax.jit(roll)(jax.random.key(seed)))
        out[policy] = {"success": float(np.mean(won)), "ncon": int(ncon.max()),
                       "nefc": int(nefc.max()), "solver_niter": int(niter.max()),
                       "at_iteration_limit": float(np.mean(niter >= limit))}
    return out


def warp_flags(task: str, episodes: int, seed: int = 0, policies=POLICIES,
               iterations: int | None = None) -> dict:
    """Share of steps (of all envs) on which Warp's overflow flags were set, and the peak of
    the constraint rows it asked for (`nefc`, counted before the njmax cut), per policy. Warp
    keeps a flag set until the env resets, so a share counts steps from an episode's first
    hit on. `iterations` replaces both the solver's and the line search's iteration limits."""
    its = {} if iterations is None else dict(solver_iterations=iterations,
                                             ls_iterations=iterations)
    out = {}
    for policy in policies:
        roll = prior_rollout(task, policy, episodes, impl="warp", **its, record=lambda s: (
            s.data._impl.overflow, s.data._impl.nefc))
        won, _, _, (flags, nefc) = jax.device_get(jax.jit(roll)(jax.random.key(seed)))
        out[policy] = {"success": float(np.mean(won)), "nefc_peak": int(nefc.max())} | {
            k: float(np.mean((flags & bit) > 0)) for k, bit in WARP_FLAGS.items()}
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.TASKS))
    p.add_argument("--episodes", type=int, default=16)
    p.add_argument("--impls", nargs="+", default=["cpu", "warp"], choices=("cpu", "warp"))
    p.add_argument("--more-iterations", type=int, default=None, metavar="N",
                   help="also run with N solver (and, on Warp, line-search) iterations: does "
                        "the limit matter?")
    a = p.parse_args(argv)
    for t in a.tasks:
        mjx_envs.canonical_task(t)
    for t in a.tasks:
        env = mjx_envs.make(t, impl="cpu")
        row = {"task": t, "max_contacts": env.spec.max_contacts, "njmax": env.njmax,
               "solver_iterations": int(env.mj_model.opt.iterations),
               "ls_iterations": int(env.mj_model.opt.ls_iterations)}
        if "cpu" in a.impls:
            row["cpu"] = cpu_peaks(t, a.episodes)
            if a.more_iterations:
                row[f"cpu_iterations_{a.more_iterations}"] = cpu_peaks(
                    t, a.episodes, solver_iterations=a.more_iterations)
        if "warp" in a.impls:
            row["warp"] = warp_flags(t, a.episodes)
            if a.more_iterations:
                row[f"warp_iterations_{a.more_iterations}"] = warp_flags(
                    t, a.episodes, iterations=a.more_iterations)
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
