"""Meta-World tasks on a Franka Panda as pure, vectorizable MuJoCo MJX envs.

    env = mjx_envs.make("drawer-open")                 # one env; batch with jax.vmap
    venv = mjx_envs.make_vec("drawer-open", 1024, obs="pixels")   # the paper's setting

`base` (physics backends, `FrankaTaskEnv` with the abstract task hooks), `tasks/` (one task
per file), `wrappers`, `vec` (`make_vec`'s `VecEnv`), `batched` (`BatchedEnv`: the batched-env
contract that `VecEnv` and `host.HostVecEnv` keep), `pixels` (Warp's batch renderer), `cpu`
(MuJoCo's C engine), `brax_env` and `gym` (other trainers' APIs), `host` (Meta-World itself).
"""

from __future__ import annotations

import jax

from mjx_envs.base import ACTION_SIZE, IMPLS, OBS_SIZE, FrankaTaskEnv, State, TaskSpec
from mjx_envs.batched import BatchedEnv, episode_steps
from mjx_envs.tasks import TASK_CLASSES
from mjx_envs.vec import VecEnv

TASKS: tuple[str, ...] = tuple(TASK_CLASSES)
# The paper's eight simulated tasks; a task's index here is its id in 8-way task embeddings.
PAPER_TASKS: tuple[str, ...] = ("bin-picking", "button-press-topdown", "door-open",
                                "door-unlock", "drawer-close", "drawer-open", "hammer",
                                "window-close")
# Meta-World's MT10 set (five of the paper's tasks and five more).
MT10: tuple[str, ...] = ("reach", "push", "pick-place", "door-open", "drawer-open",
                         "drawer-close", "button-press-topdown", "peg-insert-side",
                         "window-open", "window-close")
# Task ids: the paper's eight keep theirs (so 8-way embeddings trained on them stay valid); the
# MT10 tasks beyond them follow, in a fixed order whether or not they are ported yet.
TASK_IDS: tuple[str, ...] = PAPER_TASKS + tuple(t for t in MT10 if t not in PAPER_TASKS)
# Names `--tasks` accepts for a set of tasks.
TASK_SETS: dict[str, tuple[str, ...]] = {"mt10": MT10, "paper": PAPER_TASKS}
OBS_MODES = ("state", "pixels")


def canonical_task(task: str) -> str:
    """'drawer-open-v3' and 'drawer-open' name the same task."""
    name = task[:-3] if task.endswith("-v3") else task
    if name not in TASK_CLASSES:
        hint = " (an MT10 task not ported yet)" if name in MT10 else ""
        raise ValueError(f"unknown task {task!r}{hint}; known tasks: {', '.join(TASKS)}")
    return name


def task_id(task: str) -> int:
    """Index of `task` in TASK_IDS (accepts the -v3 suffix); the paper's tasks come first."""
    name = task[:-3] if task.endswith("-v3") else task
    if name not in TASK_IDS:
        raise ValueError(f"unknown task {task!r}; tasks with ids: {', '.join(TASK_IDS)}")
    return TASK_IDS.index(name)


def expand_tasks(names) -> tuple[str, ...]:
    """Task names with set names (TASK_SETS: "mt10", "paper") expanded, in order, without
    repeats; every task must be ported."""
    out: list[str] = []
    for n in names:
        for t in TASK_SETS.get(n.lower(), (n,)):
            t = canonical_task(t)
            if t not in out:
                out.append(t)
    return tuple(out)


def default_impl(obs: str = "state") -> str:
    """The physics backend for `obs` here: MuJoCo's C engine ("cpu") where JAX runs on the CPU
    (the fastest there, README), Warp on an accelerator (it renders, and is faster than MJX's
    JAX backend), JAX where Warp is not installed."""
    del obs
    if jax.default_backend() == "cpu":
        return "cpu"
    try:
        import warp  # noqa: F401
    except ImportError:
        return "jax"
    return "warp"


def _check(task: str, obs: str, impl: str | None) -> tuple[str, str]:
    name = canonical_task(task)
    if obs not in OBS_MODES:
        raise ValueError(f"obs must be one of {OBS_MODES}, got {obs!r}")
    impl = default_impl(obs) if impl is None else impl
    if impl not in IMPLS:
        raise ValueError(f"impl must be one of {IMPLS}, got {impl!r}")
    if obs == "pixels" and impl == "jax":
        raise ValueError("obs='pixels' needs impl='cpu' or 'warp': MJX's JAX backend cannot "
                         "render (Warp renders for both)")
    return name, impl


def make(task: str, *, obs: str = "state", impl: str | None = None, **overrides):
    """One env of `task`. `overrides` go to the task class (solver_iterations, ls_iterations,
    max_worlds). With obs="pixels" the env renders exactly one world: vmapping it raises; use
    `make_vec` for batches."""
    name, impl = _check(task, obs, impl)
    cls = TASK_CLASSES[name]
    _check_overrides(cls, overrides)
    env = cls(impl=impl, **overrides)
    if obs == "pixels":
        from mjx_envs.pixels import PixelEnv
        return PixelEnv(env)
    return env


def make_vec(task: str, num_envs: int, *, obs: str = "state", action_repeat: int = 2,
             frame_stack: int = 3, horizon: int | None = None, impl: str | None = None,
             lazy_reset: bool = True, num_runs: int = 1, **overrides) -> VecEnv:
    """`num_envs` envs of `task` in the paper's training setting (action repeat 2, 3 stacked
    84x84 frames for pixels, the task's horizon in env steps: 125, or 175 for bin-picking and
    button-press-topdown), auto-reset. frame_stack only applies to pixels. Pass
    lazy_reset=False to vmap the VecEnv itself (e.g. over seeds): see VecEnv. With pixels,
    `num_runs=R` sizes the renderer for R vmapped copies (runs) of the batch; the VecEnv must
    then be vmapped over exactly R."""
    name, impl = _check(task, obs, impl)
    if not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
    if not isinstance(num_runs, int) or num_runs < 1:
        raise ValueError(f"num_runs must be a positive int, got {num_runs!r}")
    cls = TASK_CLASSES[name]
    _check_overrides(cls, overrides)
    overrides.setdefault("max_worlds", num_envs)
    env = cls(impl=impl, **overrides)
    return VecEnv(env, num_envs, obs=obs, action_repeat=action_repeat, frame_stack=frame_stack,
                  horizon=env.horizon if horizon is None else horizon, lazy_reset=lazy_reset,
                  num_runs=num_runs)


def _check_overrides(cls, overrides: dict) -> None:
    allowed = ("solver_iterations", "ls_iterations", "max_worlds")
    bad = sorted(set(overrides) - set(allowed))
    if bad:
        raise ValueError(f"unsupported option(s) {bad} for {cls.spec.name}; allowed: {allowed}")


__all__ = ["TASKS", "PAPER_TASKS", "MT10", "TASK_IDS", "TASK_SETS", "expand_tasks", "task_id", "OBS_SIZE", "ACTION_SIZE", "make", "make_vec", "State", "TaskSpec", "FrankaTaskEnv", "VecEnv",
           "BatchedEnv", "episode_steps", "canonical_task", "default_impl"]
