"""Brax's own PPO and SAC on our tasks (`fac train --method brax-ppo | brax-sac`), state obs.

    cfg = BraxConfig(algo="ppo", task="drawer-close", frames=2_000_000)
    rows = train(cfg, "runs/drawer-close-brax-ppo")

Writes what `fac train` writes for FAC (config.json, metrics.csv with frames,
eval_success_rate, eval_return, wall_time_s; the FAC-only columns empty), so these runs sit in
sweep summaries and figures beside FAC and DrQ-v2. Evaluation is Brax's own evaluator:
`eval_episodes` episodes with the deterministic policy every `eval_every_frames` frames;
success is success at any step of an episode (`mjx_envs.brax`'s `first_success`). Wall
time includes compilation, as FAC's does.

The defaults are sized for a laptop CPU and the tasks' dense reward (Meta-World v2, <= 10 per
step), not tuned per task. Frames are env steps (agent steps x action repeat), as FAC's.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import time
from dataclasses import dataclass, field

import jax
import jax.numpy as jnp

from fac_jax.config import RunConfig, replace_paths, validate_run

ALGOS = ("ppo", "sac")


@dataclass(frozen=True)
class PPOConfig:
    num_envs: int = 256
    batch_size: int = 256
    num_minibatches: int = 8
    unroll_length: int = 10
    num_updates_per_batch: int = 4
    learning_rate: float = 3e-4
    entropy_cost: float = 1e-2
    discounting: float = 0.99
    reward_scaling: float = 0.1
    num_resets_per_eval: int = 1  # new task draws each evaluation (Brax resets to first states)
    policy_hidden: tuple[int, ...] = (256, 256)
    value_hidden: tuple[int, ...] = (256, 256, 256)


@dataclass(frozen=True)
class SACConfig:
    num_envs: int = 16  # as FAC: 16 envs, 8 updates of 256 per iteration of all envs
    batch_size: int = 256
    grad_updates_per_step: int = 8
    learning_rate: float = 3e-4
    discounting: float = 0.99
    reward_scaling: float = 1.0
    tau: float = 0.005
    min_replay_size: int = 4000
    max_replay_size: int = 1_000_000
    hidden: tuple[int, ...] = (256, 256)


@dataclass(frozen=True)
class BraxConfig(RunConfig):
    """A RunConfig (task, backend, action repeat, frames, evaluation, seed) and Brax's
    trainer: its algorithm and that algorithm's settings."""
    algo: str = "ppo"  # "ppo" or "sac"
    ppo: PPOConfig = field(default_factory=PPOConfig)
    sac: SACConfig = field(default_factory=SACConfig)


# `fac train --method brax-ppo|brax-sac`'s frames and evaluation interval where no flag sets
# them (a sweep's Brax runs take their TrainConfig's: `from_train_config`)
STANDALONE_BUDGET = {"frames": 1_000_000, "eval_every_frames": 50_000}


def validate_brax(cfg: BraxConfig) -> None:
    """Every check that can fail, before anything compiles."""
    validate_run(cfg, "state")
    if cfg.algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {cfg.algo!r}")
    p = cfg.ppo
    if cfg.algo == "ppo" and (p.batch_size * p.num_minibatches) % p.num_envs:
        raise ValueError(f"ppo.batch_size * ppo.num_minibatches ({p.batch_size} * "
                         f"{p.num_minibatches}) must be a multiple of ppo.num_envs "
                         f"({p.num_envs}), as Brax's PPO requires")


def from_train_config(cfg: RunConfig, algo: str, overrides: dict | None = None) -> BraxConfig:
    """The BraxConfig of a TrainConfig's RunConfig fields (task, backend, action repeat,
    frames, evaluation, seed), with dotted `overrides` of its own fields ("ppo.num_envs": 64);
    validated."""
    run = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(RunConfig)}
    b = replace_paths(BraxConfig(algo=algo, **run), overrides or {})
    validate_brax(b)
    return b


def ppo_config(cfg, overrides: dict | None = None) -> BraxConfig:
    """`from_train_config` for the brax-ppo method."""
    return from_train_config(cfg, "ppo", overrides)


def sac_config(cfg, overrides: dict | None = None) -> BraxConfig:
    """`from_train_config` for the brax-sac method."""
    return from_train_config(cfg, "sac", overrides)


def sweep_program(prog, out: str, mesh, *, progress: bool = True,
                  json_lines: bool | None = None, **_) -> bool:
    """A sweep program of Brax runs, one after another, each into its run folder (no
    checkpoint: a killed run starts again)."""
    import numpy as np

    from fac_jax.sweep.execute import finish, run_dir

    for r in prog.runs:
        t0 = time.perf_counter()
        rows = train(r.own, run_dir(out, r), progress=progress, json_lines=json_lines,
                     label=r.name)
        ok = np.array([bool(rows) and all(np.isfinite(x["eval_return"]) for x in rows)])
        finish(dataclasses.replace(prog, runs=(r,)), out, [r], {r.name: rows}, ok,
               time.perf_counter() - t0, mesh)
    return True


@contextlib.contextmanager
def jax_compat():
    """Brax 0.14 calls `jax.device_put_replicated`, which JAX 0.10 removed; this puts back
    its documented drop-in (stack one copy per device) while a Brax trainer runs."""
    had = "device_put_replicated" in vars(jax)

    def device_put_replicated(x, devices):
        return jax.tree.map(lambda y: jax.device_put(
            jnp.stack([jnp.asarray(y)] * len(devices)), devices[0]), x)

    if not had:
        jax.device_put_replicated = device_put_replicated
    try:
        yield
    finally:
        if not had:
            del jax.device_put_replicated


def _trainer(cfg: BraxConfig, env, progress_fn):
    """-> a zero-argument call of Brax's train function for cfg."""
    import functools

    # the env repeats actions itself (exact first_success), so Brax counts agent steps
    common = dict(environment=env, num_timesteps=-(-cfg.frames // cfg.action_repeat),
                  episode_length=env.episode_length, action_repeat=1,
                  num_evals=cfg.frames // cfg.eval_every_frames + 1,
                  num_eval_envs=cfg.eval_episodes, normalize_observations=True, seed=cfg.seed,
                  progress_fn=progress_fn)
    if cfg.algo == "ppo":
        from brax.training.agents.ppo import networks, train as ppo

        p = cfg.ppo
        nets = functools.partial(networks.make_ppo_networks,
                                 policy_hidden_layer_sizes=p.policy_hidden,
                                 value_hidden_layer_sizes=p.value_hidden)
        return functools.partial(
            ppo.train, **common, num_envs=p.num_envs, batch_size=p.batch_size,
            num_minibatches=p.num_minibatches, unroll_length=p.unroll_length,
            num_updates_per_batch=p.num_updates_per_batch, learning_rate=p.learning_rate,
            entropy_cost=p.entropy_cost, discounting=p.discounting,
            reward_scaling=p.reward_scaling, num_resets_per_eval=p.num_resets_per_eval,
            deterministic_eval=True, network_factory=nets)
    from brax.training.agents.sac import networks, train as sac

    s = cfg.sac
    nets = functools.partial(networks.make_sac_networks, hidden_layer_sizes=s.hidden)
    return functools.partial(
        sac.train, **common, num_envs=s.num_envs, batch_size=s.batch_size,
        grad_updates_per_step=s.grad_updates_per_step, learning_rate=s.learning_rate,
        discounting=s.discounting, reward_scaling=s.reward_scaling, tau=s.tau,
        min_replay_size=s.min_replay_size, max_replay_size=s.max_replay_size,
        network_factory=nets)


def config_json(cfg: BraxConfig) -> str:
    """The config.json text of a Brax run (`fac train` and `fac sweep` write the same)."""
    return json.dumps(dataclasses.asdict(cfg) | {"trainer": f"brax-{cfg.algo}"}, indent=2,
                      sort_keys=True)


def train(cfg: BraxConfig, out: str, *, progress: bool = True, json_lines: bool | None = None,
          label: str = "") -> list[dict]:
    """Runs Brax's trainer for `cfg` into `out` (config.json, metrics.csv); returns the rows.
    With `progress` each evaluation is printed as a JSON line (`json_lines`, default: when
    stdout is not a terminal) or `format_row`'s line after `label`."""
    import mjx_envs
    from fac_jax.progress import format_row, json_output
    from fac_jax.run_files import write_rows, write_text
    from mjx_envs.brax import brax_env

    validate_brax(cfg)
    os.makedirs(out, exist_ok=True)
    write_text(os.path.join(out, "config.json"), config_json(cfg))
    impl = cfg.impl or mjx_envs.default_impl()
    n_envs = max(cfg.ppo.num_envs if cfg.algo == "ppo" else cfg.sac.num_envs,
                 cfg.eval_episodes)
    env = brax_env(cfg.task, cfg.action_repeat, impl=impl,
                   **({"max_worlds": n_envs} if impl == "warp" else {}))
    rows: list[dict] = []
    t0 = time.perf_counter()
    path = os.path.join(out, "metrics.csv")
    as_json = json_output() if json_lines is None else json_lines

    def progress_fn(step, metrics):
        rows.append({"frames": int(step) * cfg.action_repeat,
                     "eval_success_rate": float(metrics["eval/episode_first_success"]),
                     "eval_return": float(metrics["eval/episode_reward"]),
                     "wall_time_s": time.perf_counter() - t0,
                     "diverged": int(metrics.get("eval/episode_diverged", 0) > 0)})
        write_rows(path, rows)
        r = rows[-1]
        if progress and as_json:
            print(json.dumps({k: r[k] for k in ("frames", "eval_success_rate", "eval_return",
                                                "wall_time_s")}), flush=True)
        elif progress:
            print(format_row(r, r["frames"] / max(r["wall_time_s"], 1e-9), label), flush=True)

    with jax_compat():
        _trainer(cfg, env, progress_fn)()
    return rows


def train_cli(method, known, rest: list[str]) -> int:
    """`fac train --method brax-ppo|brax-sac [BraxConfig flags]`: one run of Brax's trainer
    into its folder; -> the exit code."""
    import sys

    import tyro

    from fac_jax.cli import print_summary, quiet_warp
    from fac_jax.progress import json_output
    from fac_jax.runner import summary

    if known.resume:
        print("fac train: error: --resume: Brax's trainers keep no checkpoint here; start "
              "the run again", file=sys.stderr)
        return 2
    algo = method.name.removeprefix("brax-")
    cfg = tyro.cli(BraxConfig, default=BraxConfig(algo=algo, **STANDALONE_BUDGET),
                   args=rest, prog=f"fac train --method {method.name}",
                   description="Brax's PPO or SAC on a task (state observations)")
    if cfg.algo != algo:
        print(f"fac train: error: --method {method.name} with --algo {cfg.algo}",
              file=sys.stderr)
        return 2
    out = known.out or os.path.join("runs", f"{cfg.task}-{method.name}-s{cfg.seed}")
    try:
        validate_brax(cfg)
        quiet_warp(known)
        rows = train(cfg, out, json_lines=json_output(known.json))
    except (ValueError, FileNotFoundError) as e:
        print(f"fac train: error: {e}", file=sys.stderr)
        return 2
    print_summary(summary(rows, out), json_output(known.json))
    return 0
