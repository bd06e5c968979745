"""Methods: what `fac train --method NAME`, `fac sweep` and a grid's `Variant(method=NAME)` run.

A `Method` declares how its runs go: "batched" (many runs of one structure vmapped in one
compiled program, sharded over the devices, in checkpointed evaluation chunks: FAC, DrQ-v2,
BC, the prior alone) or "own-folder" (one run at a time through its own trainer, into its own
folder: Brax's PPO and SAC). Its entry points are "module:function" names, imported when
called, so a command checks its method (an unknown name is a one-line error naming the known
ones) before JAX loads.

A new baseline is one module and one `register_method(Method(...))` (docs/design.md, "Adding
a baseline").
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

from fac_jax import config as C

BATCHED, OWN_FOLDER = "batched", "own-folder"
OBS_TYPES = ("state", "pixels")


@dataclass(frozen=True)
class Method:
    name: str
    runs: str  # BATCHED or OWN_FOLDER
    # runs a sweep Program of this method: fn(prog, out, mesh, **options) -> finished (bool);
    # options as `fac_jax.sweep.execute.run_program`'s
    sweep: str
    # TrainConfig overrides the method starts from (a variant's overrides go on top)
    config: dict = field(default_factory=dict)
    obs_types: tuple[str, ...] = OBS_TYPES  # a sweep leaves the method's runs out on others
    # how `fac train --method NAME` runs it: fn(method, known, rest) -> exit code; None: in
    # sweeps only
    cli: str | None = None
    # own-folder methods: fn(cfg, overrides) -> the run's own config (from its TrainConfig's
    # RunConfig fields: task, frames, seed, evaluation, ...), and fn(own) -> its config.json
    # text; `own_fields` are the heads of the dotted overrides that set the own config ("ppo"
    # for "ppo.num_envs")
    own_config: str | None = None
    config_json: str | None = None
    own_fields: tuple[str, ...] = ()
    description: str = ""


METHODS: dict[str, Method] = {}


def register_method(m: Method) -> Method:
    """Adds `m` to METHODS; a name taken, a bad `runs` or an own-folder method without its own
    config is an error."""
    if m.name in METHODS:
        raise ValueError(f"method {m.name!r} is registered already")
    if m.runs not in (BATCHED, OWN_FOLDER):
        raise ValueError(f"method {m.name!r}: runs must be {BATCHED!r} or {OWN_FOLDER!r}")
    if m.runs == OWN_FOLDER and not (m.own_config and m.config_json):
        raise ValueError(f"method {m.name!r}: an own-folder method names its own_config and "
                         "config_json")
    bad = [o for o in m.obs_types if o not in OBS_TYPES]
    if bad:
        raise ValueError(f"method {m.name!r}: obs_types must be among {OBS_TYPES}, got {bad}")
    METHODS[m.name] = m
    return m


def get(name: str) -> Method:
    """The registered method `name`; else an error naming the known ones."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; known: {', '.join(METHODS)}")
    return METHODS[name]


def entry(ref: str):
    """The function a "module:function" name names."""
    module, _, fn = ref.partition(":")
    return getattr(importlib.import_module(module), fn)


def check_preset(name: str, preset: str) -> None:
    """A config preset (`fac_jax.config.PRESETS`) is FAC's: with another method, an error."""
    get(name)
    if preset != "fac" and name != "fac":
        raise ValueError(f"--preset names FAC's config presets ({', '.join(C.PRESETS)}); "
                         f"with --method {name} set fields with flags or --set")


def train_config(name: str, preset: str = "fac") -> C.TrainConfig:
    """The TrainConfig a method starts from: its own overrides, and with `fac` one of its
    config presets (`fac_jax.config.PRESETS`)."""
    check_preset(name, preset)
    return C.preset(preset, C.replace_paths(C.TrainConfig(), get(name).config))


# DrQ-v2 as published: its MLPs without LayerNorm, no priors, no success buffer
_DRQV2 = {"agent.layernorm_mlp": False, "agent.use_success_buffer": False,
          "prior.policy": "none", "prior.value": "none", "prior.success": "none"}
_EXECUTE = "fac_jax.sweep.execute"
_TRAIN = dict(runs=BATCHED, sweep=f"{_EXECUTE}:train_program", cli="fac_jax.cli:train_run")

register_method(Method("fac", **_TRAIN, description="FAC: DrQ-v2 with the three foundation "
                       "priors (its config presets: fac_jax.config.PRESETS)"))
register_method(Method("drqv2", **_TRAIN, config=_DRQV2 | {"agent.reward": "env"},
                       description="DrQ-v2 on the dense reward"))
register_method(Method(
    "drqv2-success", **_TRAIN,
    config=_DRQV2 | {"agent.reward": "success", "agent.lam": 1.0, "prior.success": "ground_truth"},
    description="DrQ-v2 on the 0/1 success reward (the success prior's)"))
register_method(Method(
    "drqv2-warmup", **_TRAIN,
    config=_DRQV2 | {"agent.reward": "env", "agent.pretrain_demos": 10, "agent.beta": 0.0,
                     "prior.policy": "expert"},
    description="the actor behaviour-cloned on 10 successful prior demos, then DrQ-v2 on the "
                "dense reward"))
register_method(Method(
    "bc", runs=BATCHED, sweep=f"{_EXECUTE}:bc_program",
    config={"agent.pretrain_demos": 100, "agent.pretrain_rounds": 8},
    description="an actor behaviour-cloned on the successful episodes of pretrain_rounds x "
                "num_envs prior episodes (at most pretrain_demos), evaluated without RL"))
register_method(Method("prior", runs=BATCHED, sweep=f"{_EXECUTE}:prior_program",
                       description="the policy prior alone, evaluated (eval_episodes per run)"))
for _algo in ("ppo", "sac"):
    register_method(Method(
        f"brax-{_algo}", runs=OWN_FOLDER, sweep="fac_jax.brax_train:sweep_program",
        obs_types=("state",), cli="fac_jax.brax_train:train_cli",
        own_config=f"fac_jax.brax_train:{_algo}_config",
        config_json="fac_jax.brax_train:config_json", own_fields=("ppo", "sac"),
        description=f"Brax's own {_algo.upper()} on the dense reward (state obs)"))
