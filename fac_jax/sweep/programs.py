"""A grid expanded into runs, and runs grouped into programs.

Runs that differ only in seed, in the float hyper-parameters of `HParams` and in the numbers of
their prior specs (`expert+invert(0.2)` vs `expert+invert(0.5)`, `oracle(0)`, noise rates: prior
params) share one compiled program (`jit(shard_map(vmap(train)))`); anything else (task, obs,
sizes, prior kind, method) makes a separate program. A method that runs in its own folder
(`fac_jax.methods`: Brax's trainers) is one run per program.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from dataclasses import dataclass
from typing import Any

import jax

from fac_jax.sweep.grids import Grid, Variant, check_fixed
from fac_jax import config as C
from fac_jax import methods as M
from fac_jax.agent import HParams

HPARAM_FIELDS = tuple(f.name for f in dataclasses.fields(HParams))


@dataclass(frozen=True)
class Run:
    name: str          # unique in the sweep; also its folder name
    task: str
    variant: str
    method: str  # a name in fac_jax.methods.METHODS
    seed: int
    cfg: C.TrainConfig
    own: Any = None  # an own-folder method's own config (Brax's: fac_jax.brax_train.BraxConfig)
    # cfg's priors, built once (fac_jax.config.resolve): {"policy", "value", "success"}; their
    # `prior_signature` groups runs, their params go to the program of another run's cfg
    priors: dict | None = dataclasses.field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Program:
    id: str
    method: str
    runs: tuple[Run, ...]


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9.()+-]+", "_", s).strip("_")


def expand(grid: Grid, tasks=None, seeds: int | None = None, frames: int | None = None,
           extra: dict | None = None) -> list[Run]:
    """Every run of the grid, each config validated (errors name the variant) before any
    compile."""
    import mjx_envs

    frames, extra = check_fixed(grid, frames, extra)
    tasks = mjx_envs.expand_tasks(tasks or grid.tasks)  # "mt10" -> its ten tasks
    seeds = grid.seeds if seeds is None else seeds
    if seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {seeds}")
    names = [v.name for v in grid.variants]
    if len(set(names)) != len(names):
        raise ValueError(f"grid {grid.name!r} has duplicate variant names: {names}")
    for v in grid.variants:
        try:
            M.get(v.method)
        except ValueError as e:
            raise ValueError(f"variant {v.name!r}: {e}") from None
    runs, failed = [], {}  # variant -> ([tasks], the first task's error)
    for task in tasks:
        task = mjx_envs.canonical_task(task)
        for v in grid.variants:
            method = M.METHODS[v.method]
            clash = {k for k in extra if k in v.overrides and extra[k] != v.overrides[k]}
            if clash:  # e.g. --set prior.value=vip:P would undo "w/o value prior"'s oracle(0)
                k = sorted(clash)[0]
                raise ValueError(f"--set {k}={extra[k]!r} would replace variant {v.name!r}'s own "
                                 f"{k}={v.overrides[k]!r} (what that variant tests); write a grid "
                                 "file that sets it per variant instead")
            try:
                runs += _variant_runs(grid, v, method, task, frames, seeds, extra)
            except (ValueError, KeyError) as e:  # every task checked, then one error
                failed.setdefault(v.name, ([], e))[0].append(task)
    if failed:
        raise ValueError("; ".join(f"variant {name!r} on {', '.join(ts)}: {e}"
                                   for name, (ts, e) in failed.items()))
    return runs


def _variant_runs(grid: Grid, v: Variant, method: M.Method, task: str, frames: int,
                  seeds: int, extra: dict) -> list[Run]:
    """Variant `v`'s runs on `task`, one per seed (none where the method does not take the
    observation type)."""
    # an own-folder method's own overrides ("ppo.num_envs") set its own config
    own = {k: x for k, x in v.overrides.items() if k.split(".")[0] in method.own_fields}
    base = C.replace_paths(C.TrainConfig(), method.config)
    obs = {**grid.base, **v.overrides, **extra}.get("obs_type", base.obs_type)
    over = {**grid.base, **v.overrides, **v.by_obs.get(obs, {}), **extra,
            "task": task, "frames": frames}
    cfg = C.replace_paths(base, {k: x for k, x in over.items() if k not in own})
    built = C.resolve(cfg)
    if cfg.obs_type not in method.obs_types:
        return []
    runs = []
    for s in range(seeds):
        c = dataclasses.replace(cfg, seed=cfg.seed + s)
        mine = M.entry(method.own_config)(c, own) if method.own_config else None
        runs.append(Run(f"{task}--{_slug(v.name)}--s{c.seed}", task, v.name, method.name,
                        c.seed, c, mine, built))
    return runs


_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def prior_signature(built: dict) -> str:
    """What must match for two runs' priors (`built`: {"policy", "value", "success"}) to share
    a program: each prior's kind (its name, numbers dropped), what it reads, and its params'
    tree structure, shapes and dtypes. The numbers (corruption and noise rates, value scale,
    network weights) are params, vmapped."""
    sig = {}
    for kind, prior in built.items():
        leaves, treedef = jax.tree.flatten(prior.params)
        sig[kind] = [_NUMBER.sub("#", prior.name), prior.reads, prior.active, str(treedef),
                     [(tuple(x.shape), str(x.dtype)) for x in leaves]]
    return json.dumps(sig, sort_keys=True)


def structure(run: Run) -> str:
    """What must match for runs to share a program: the config without seed, HParams and the
    numbers inside prior specs (see `prior_signature`)."""
    d = dataclasses.asdict(run.cfg)
    d.pop("seed")
    d["prior"] = prior_signature(run.priors)
    static_lr = run.cfg.agent.pretrain_demos > 0  # BC pre-training reads lr statically
    for f in HPARAM_FIELDS:
        if not (f == "lr" and static_lr):
            d["agent"].pop(f)
    return json.dumps({"method": run.method, "cfg": d}, sort_keys=True)


def group(runs: list[Run], max_runs: int, devices: int = 1, runs_that_fit=None
          ) -> list[Program]:
    """Programs of at most max_runs runs each, in first-seen order. `runs_that_fit(cfg)`, if
    given, caps a structure's programs at the runs its devices hold in memory (all
    `devices` together)."""
    if max_runs < 1:
        raise ValueError(f"max runs per program must be >= 1, got {max_runs}")
    by: dict[str, list[Run]] = {}
    for r in runs:
        by.setdefault(structure(r), []).append(r)
    programs = []
    for rs in by.values():
        if M.get(rs[0].method).runs == M.OWN_FOLDER:
            cap = 1  # its own trainer runs one run
        else:
            cap = max_runs if runs_that_fit is None else min(max_runs, runs_that_fit(rs[0].cfg))
        for i in range(0, len(rs), cap):
            part = tuple(rs[i:i + cap])
            programs.append(renamed(Program("", part[0].method, part)))
    return programs


def renamed(prog: Program) -> Program:
    """`prog` with the id its runs give it (task, a hash of their names): the folder of its
    checkpoint."""
    h = hashlib.sha1("\n".join(r.name for r in prog.runs).encode()).hexdigest()[:10]
    return Program(f"{prog.runs[0].task}-{h}", prog.method, prog.runs)


def share(prog: Program, index: int, count: int) -> Program | None:
    """Process `index` of `count`'s contiguous share of a program's runs (None when it gets
    none), with its own id so each process checkpoints its share apart."""
    if count == 1:
        return prog
    n, extra = divmod(len(prog.runs), count)
    start = index * n + min(index, extra)
    part = prog.runs[start:start + n + (index < extra)]
    return Program(f"{prog.id}-p{index}of{count}", prog.method, part) if part else None
