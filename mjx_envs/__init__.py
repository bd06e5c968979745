"""Meta-World tasks on a Franka Panda as pure, vectorizable MuJoCo MJX envs.

    env = mjx_envs.make("drawer-open")                 # one env; batch with jax.vmap
    venv = mjx_envs.make_vec("drawer-open", 1024, obs_type="pixels")   # the paper's observations

`registry` (one line per task: id, env class, Meta-World's scripted policy, horizon),
`base` (physics backends, `FrankaTaskEnv` with the abstract task hooks), `tasks/` (one task
per file), `wrappers`, `vec` (`make_vec`'s `VecEnv`), `batched` (`BatchedEnv`: the batched-env
contract that `VecEnv` and `sawyer.SawyerVecEnv` keep), `pixels` (Warp's batch renderer), `cpu`
(MuJoCo's C engine), `brax` and `gym` (other trainers' APIs), `sawyer` (Meta-World's own Sawyer envs).
"""

from __future__ import annotations

import importlib

from mjx_envs.names import (ACTION_REPEAT, ACTION_SIZE, FRAME_STACK, IMPLS, MT10, MT10_EXTRA,
                            OBS_SIZE, OBS_TYPES, PAPER_TASKS, TASK_IDS, TASK_SETS, TASKS,
                            canonical_task, check_choice, default_impl, expand_tasks,
                            task_entry, task_id)
from mjx_envs.registry import REGISTRY, TaskEntry, env_class

# Loaded on first use, so that `import mjx_envs` (and a command line checking its input)
# does not load MuJoCo, MJX and Warp.
_LAZY = {"FrankaTaskEnv": "mjx_envs.base", "State": "mjx_envs.base",
         "TaskSpec": "mjx_envs.base", "BatchedEnv": "mjx_envs.batched",
         "episode_steps": "mjx_envs.batched", "VecEnv": "mjx_envs.vec"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'mjx_envs' has no attribute {name!r}")


def _check(task: str, obs_type: str, impl: str | None) -> tuple[str, str]:
    name = check_choice(task, obs_type, impl)
    return name, default_impl(obs_type) if impl is None else impl


def make(task: str, *, obs_type: str = "state", impl: str | None = None, **overrides):
    """One env of `task`. `overrides` go to the task class (solver_iterations, ls_iterations,
    max_worlds). With obs_type="pixels" the env renders exactly one world: vmapping it raises; use
    `make_vec` for batches."""
    name, impl = _check(task, obs_type, impl)
    cls = env_class(task_entry(name))
    _check_overrides(cls, overrides)
    env = cls(impl=impl, **overrides)
    if obs_type == "pixels":
        from mjx_envs.pixels import PixelEnv
        return PixelEnv(env)
    return env


def make_vec(task: str, num_envs: int, *, obs_type: str = "state",
             action_repeat: int = ACTION_REPEAT, frame_stack: int = FRAME_STACK,
             horizon: int | None = None, impl: str | None = None, lazy_reset: bool = True,
             **overrides):
    """`num_envs` envs of `task` in the paper's training setting (action repeat ACTION_REPEAT,
    FRAME_STACK stacked 84x84 frames for pixels, the task's horizon in env steps: its registry
    entry's, 125, 150 or 175), auto-reset. frame_stack only applies to pixels. Resets are computed
    only on steps where an env finished, under a `jax.vmap` of the VecEnv (runs, seeds) where
    an env of any copy did; lazy_reset=False computes them every step. Vmapped over R copies
    on Warp, pass `max_worlds=R * num_envs` (Warp's buffers are sized for that many worlds)."""
    from mjx_envs.vec import VecEnv

    name, impl = _check(task, obs_type, impl)
    if not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
    cls = env_class(task_entry(name))
    _check_overrides(cls, overrides)
    overrides.setdefault("max_worlds", num_envs)
    env = cls(impl=impl, **overrides)
    return VecEnv(env, num_envs, obs_type=obs_type, action_repeat=action_repeat,
                  frame_stack=frame_stack,
                  horizon=env.horizon if horizon is None else horizon, lazy_reset=lazy_reset)


def _check_overrides(cls, overrides: dict) -> None:
    allowed = ("solver_iterations", "ls_iterations", "max_worlds")
    bad = sorted(set(overrides) - set(allowed))
    if bad:
        raise ValueError(f"unsupported option(s) {bad} for {cls.spec.name}; allowed: {allowed}")


def brax_env(task: str, action_repeat: int = 1, **make_kwargs):
    """`mjx_envs.brax.brax_env`: a `brax.envs.Env` of `task` (loads Brax on first use)."""
    from mjx_envs.brax import brax_env as make_brax_env
    return make_brax_env(task, action_repeat, **make_kwargs)


__all__ = ["TASKS", "PAPER_TASKS", "MT10", "MT10_EXTRA", "TASK_IDS", "TASK_SETS", "expand_tasks",
           "OBS_TYPES", "IMPLS", "task_id", "task_entry", "REGISTRY", "TaskEntry", "env_class",
           "OBS_SIZE", "ACTION_SIZE", "ACTION_REPEAT", "FRAME_STACK",
           "make", "make_vec", "brax_env", "State", "TaskSpec", "FrankaTaskEnv", "VecEnv",
           "BatchedEnv", "episode_steps", "canonical_task", "check_choice", "default_impl"]
