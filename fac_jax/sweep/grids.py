"""Sweep grids: which variants of `fac train` a sweep runs, named after the paper's figures.

A grid is variants x tasks x seeds. A variant is a method (`fac_jax.methods`: "fac", "drqv2",
"bc", "prior", "brax-ppo", ...) plus dotted config overrides (`{"prior.policy":
"expert+invert(0.2)"}`) on the method's own defaults; a method that takes only some
observation types (Brax's: state) is left out of sweeps of the others. A GRID file is a Python
file defining `GRID = Grid(...)`.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
from dataclasses import dataclass, field

import mjx_envs


@dataclass(frozen=True)
class Variant:
    name: str
    method: str = "fac"  # a name in fac_jax.methods.METHODS
    overrides: dict = field(default_factory=dict)
    # more overrides per observation type ({"pixels": {...}}), e.g. a value prior that reads
    # what the agent sees; --set still replaces them
    by_obs: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Grid:
    name: str
    variants: tuple[Variant, ...]
    # the paper's eight (in TASKS order); `fac sweep GRID --tasks mt10` for Meta-World's MT10
    tasks: tuple[str, ...] = tuple(t for t in mjx_envs.TASKS if t in mjx_envs.PAPER_TASKS)
    seeds: int = 3
    frames: int = 100_000
    base: dict = field(default_factory=dict)  # overrides shared by every variant
    description: str = ""


V = Variant
# The built-in ablations are written in their batched form: each setting as the numbers that
# remove or corrupt a term, computing exactly what the preset does, so that a task's whole
# grid shares one compiled program (programs.prior_signature) instead of one per setting:
#   policy priors   = expert+discretize(d)+uniform(u)+invert(i) (`policy_prior`): a rate 0
#                     never acts, discretize(1) is discretize; clean = (0, 0, 0)
#   w/o policy prior  = agent.beta 0             (as prior.policy none: L_reg weighted 0)
#   w/o value prior   = prior.value oracle(0)    (as none: M_V = 0)
#   w/o success prior = agent.lam 0, agent.alpha 0  (as none: no lambda*M_R, no L_succ)
#   w/o success buffer = agent.alpha 0          (as agent.use_success_buffer False)
#   ground truth    = noisy(0,0); w/o success prior = noisy(0,1) (M_R never 1)
# with the defaults q_filter False and warmup_prior_episodes 0 (they read the policy prior).
# tests/test_sweep_variants.py checks the equivalences; the presets stay for `fac train`.


def policy_prior(discretize: float = 0.0, uniform: float = 0.0, invert: float = 0.0) -> str:
    """The expert with the paper's corruptions at these rates, in the one form every
    policy-noise variant shares (one compiled program per task)."""
    return f"expert+discretize({discretize:g})+uniform({uniform:g})+invert({invert:g})"


POLICY_NOISE = (
    V("clean", overrides={"prior.policy": policy_prior()}),
    V("discretized", overrides={"prior.policy": policy_prior(discretize=1)}),
    V("disc+uniform(0.2)", overrides={"prior.policy": policy_prior(discretize=1, uniform=0.2)}),
    V("disc+uniform(0.5)", overrides={"prior.policy": policy_prior(discretize=1, uniform=0.5)}),
    V("invert(0.2)", overrides={"prior.policy": policy_prior(invert=0.2)}),
    V("invert(0.5)", overrides={"prior.policy": policy_prior(invert=0.5)}),
)
# our distilled success classifier by its shipped name (priors/weights/success.msgpack, from
# python -m priors.learned_success; its training record and held-out error rates: success.json),
# so a run's config.json names it the same on every machine
LEARNED_SUCCESS = "learned"
# the same network trained the paper's way, on paper-like FAC runs' replay
# (priors/weights/success-replay.msgpack: experiments.success_replay, priors.learned_success --data)
REPLAY_SUCCESS = "learned-replay"
# the paper's policy prior succeeds alone 0-45% of the time, per task (App. A.5, Tab. 6): `weak` is
# the corrupted expert calibrated to each task's rate (priors.weak; priors/weights/weak.json)
MAIN_PRIOR = {"prior.policy": "weak"}
# the `main` grid's FAC values states with VIP trained on what it sees (priors.vip): the state
# VIP on state runs, the pixel VIP on pixel runs, as the paper's VIP saw images
MAIN_VALUE = {"state": {"prior.value": "vip-state"}, "pixels": {"prior.value": "vip"}}
# one corruption level for every task (the `main` grid's prior before `weak`; the stability and
# success-rule grids use it)
CORRUPTED_PRIOR = {"prior.policy": "expert+discretize+uniform(0.5)"}

BUILTIN: dict[str, Grid] = {
    "main": Grid("main", (
        V("FAC", overrides=MAIN_PRIOR, by_obs=MAIN_VALUE),
        V("DrQ-v2", method="drqv2"),
        V("DrQ-v2 warm-up", method="drqv2-warmup", overrides=MAIN_PRIOR),
        V("prior policy", method="prior", overrides=MAIN_PRIOR),
        # BC keeps the successful episodes (at most 100) of 8 x num_envs prior episodes
        V("BC (prior demos)", method="bc", overrides=MAIN_PRIOR),
        V("Brax PPO", method="brax-ppo"),  # state obs only
        V("Brax SAC", method="brax-sac"),
    ), description="Fig. 6: FAC (the calibrated `weak` policy prior, VIP value prior, ground-"
                   "truth success) against DrQ-v2, DrQ-v2 with a BC warm-up, the prior alone, "
                   "an actor behaviour-cloned on up to 100 successful prior demos and (state "
                   "obs) Brax's PPO and SAC on the dense reward"),
    # the ablations start from the paper-like FAC of `main` (PAPER_PRIORS: `weak` + VIP +
    # ground truth); the policy-noise grid corrupts the expert, as the paper corrupts its prior
    "prior-ablation": Grid("prior-ablation", (
        V("FAC", overrides=MAIN_PRIOR, by_obs=MAIN_VALUE),
        V("w/o policy prior", overrides=MAIN_PRIOR | {"agent.beta": 0.0}, by_obs=MAIN_VALUE),
        V("w/o value prior", overrides=MAIN_PRIOR | {"prior.value": "oracle(0)"}),
        V("w/o success prior", overrides=MAIN_PRIOR | {"agent.lam": 0.0, "agent.alpha": 0.0},
          by_obs=MAIN_VALUE),
        V("w/o success buffer", overrides=MAIN_PRIOR | {"agent.alpha": 0.0}, by_obs=MAIN_VALUE),
    ), description="Fig. 8a: each foundation prior of the paper-like FAC (`weak` policy, VIP "
                   "value, ground-truth success) removed in turn"),
    "policy-noise": Grid("policy-noise", tuple(
        dataclasses.replace(v, by_obs=MAIN_VALUE) for v in POLICY_NOISE),
        description="Fig. 8b: FAC (VIP value prior) with corrupted expert policy priors"),
    "success-noise": Grid("success-noise", tuple(
        V(name, overrides=MAIN_PRIOR | o, by_obs=MAIN_VALUE) for name, o in (
        ("ground truth", {"prior.success": "noisy(0,0)"}),
        ("noisy 1.7%/9.9%", {"prior.success": "noisy(0.017,0.099)"}),
        ("learned", {"prior.success": LEARNED_SUCCESS}),
        ("learned on replay", {"prior.success": REPLAY_SUCCESS}),
        ("w/o success prior", {"prior.success": "noisy(0,1)"}))),
        description="Fig. 8c: the paper-like FAC's success-reward prior: ground truth, flipped "
                    "at the paper's error rates, our classifier learned on scripted rollouts "
                    "and on FAC's replay (the paper's way), none"),
    "success-only": Grid("success-only", (
        V("FAC", overrides=MAIN_PRIOR, by_obs=MAIN_VALUE), V("DrQ-v2*", method="drqv2-success"),
    ), description="Fig. 13: the paper-like FAC against DrQ-v2 on the 0/1 success reward"),
}


def check_fixed(grid: Grid, frames: int | None, extra: dict | None) -> tuple[int, dict]:
    """(frames per run, the other overrides) of a sweep of `grid` given --frames and --set
    `extra`; raises where two settings of one field disagree: --frames and --set frames=N, a
    --set task= (the grid or --tasks names the tasks), or a --set of a field the grid's `base`
    sets otherwise."""
    extra = dict(extra or {})
    setting = extra.pop("frames", None)
    if frames is not None and setting is not None and frames != setting:
        raise ValueError(f"--frames {frames} and --set frames={setting} disagree; give one")
    frames = frames if frames is not None else setting
    if "task" in extra:
        raise ValueError(f"--set task={extra['task']!r}: a sweep's tasks are the grid's "
                         f"({', '.join(grid.tasks)}) or --tasks; give --tasks instead")
    clash = sorted(k for k in extra if k in grid.base and extra[k] != grid.base[k])
    if clash:
        k = clash[0]
        raise ValueError(f"--set {k}={extra[k]!r} disagrees with grid {grid.name!r}'s own "
                         f"{k}={grid.base[k]!r}; change the grid file instead")
    return (grid.frames if frames is None else frames), extra


def default_sweep_dir(spec: str) -> str:
    """`fac sweep`'s folder without --out: sweeps/NAME, NAME a built-in grid's name or a grid
    file's name without .py (sweeps/door_open_swaps, wherever the file is)."""
    return os.path.join("sweeps", os.path.splitext(os.path.basename(spec))[0])


def load_grid(spec: str) -> Grid:
    """A built-in name or a Python file defining GRID."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    if not spec.endswith(".py"):
        raise ValueError(f"unknown grid {spec!r}: give a built-in ({', '.join(BUILTIN)}) or a "
                         "Python file that defines GRID = Grid(...)")
    if not os.path.exists(spec):
        raise FileNotFoundError(f"grid file {spec} does not exist")
    mod_spec = importlib.util.spec_from_file_location("fac_sweep_grid", spec)
    mod = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(mod)
    grid = getattr(mod, "GRID", None)
    if not isinstance(grid, Grid):
        raise ValueError(f"{spec} must define GRID = fac_jax.sweep.Grid(...)")
    return grid
