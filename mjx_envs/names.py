"""Task names, observation modes and physics backends, and the one check of a (task, obs,
impl) choice. Imports nothing heavy, so command lines validate input before loading MuJoCo."""

from __future__ import annotations

from mjx_envs.registry import REGISTRY, TaskEntry

# Every task `mjx_envs.make` builds, in the registry's order (mjx_envs.registry).
TASKS: tuple[str, ...] = tuple(t.name for t in REGISTRY)
# The paper's eight simulated tasks; a task's index here is its id in 8-way task embeddings.
PAPER_TASKS: tuple[str, ...] = ("bin-picking", "button-press-topdown", "door-open",
                                "door-unlock", "drawer-close", "drawer-open", "hammer",
                                "window-close")
# Meta-World's MT10 set (five of the paper's tasks and five more).
MT10: tuple[str, ...] = ("reach", "push", "pick-place", "door-open", "drawer-open",
                         "drawer-close", "button-press-topdown", "peg-insert-side",
                         "window-open", "window-close")
# Tasks by id (the registry's): the paper's eight keep theirs (so 8-way embeddings trained on
# them stay valid); MT10's others follow, then any task added since.
TASK_IDS: tuple[str, ...] = tuple(t.name for t in sorted(REGISTRY, key=lambda t: t.id))
_ENTRIES: dict[str, TaskEntry] = {t.name: t for t in REGISTRY}
# MT10's tasks beyond the paper's eight
MT10_EXTRA: tuple[str, ...] = tuple(t for t in MT10 if t not in PAPER_TASKS)
# Names `--tasks` accepts for a set of tasks.
TASK_SETS: dict[str, tuple[str, ...]] = {"mt10": MT10, "paper": PAPER_TASKS}
OBS_TYPES = ("state", "pixels")
# "cpu": MuJoCo's C engine (mjx_envs.cpu); "jax", "warp": MJX's backends
IMPLS = ("cpu", "jax", "warp")
ACTION_SIZE = 4
# the paper's training setting: each action held for 2 env steps; 3 stacked frames (pixels)
ACTION_REPEAT = 2
FRAME_STACK = 3
DEFAULT_TASK = "drawer-close"  # every command's and config's default task
OBS_SIZE = 39


def strip_version(task: str) -> str:
    """'drawer-open-v3' -> 'drawer-open' (Meta-World's names carry the suffix)."""
    return task[:-3] if task.endswith("-v3") else task


def canonical_task(task: str) -> str:
    """'drawer-open-v3' and 'drawer-open' name the same task."""
    name = strip_version(task)
    if name not in TASKS:
        raise ValueError(f"unknown task {task!r}; known tasks: {', '.join(TASKS)}")
    return name


def task_entry(task: str) -> TaskEntry:
    """`task`'s registry entry (accepts the -v3 suffix; unknown names raise ValueError)."""
    return _ENTRIES[canonical_task(task)]


def task_id(task: str) -> int:
    """`task`'s id (accepts the -v3 suffix): its index in TASK_IDS, the paper's tasks first."""
    return task_entry(task).id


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


def default_impl(obs_type: str = "state") -> str:
    """The physics backend for `obs_type` here: MuJoCo's C engine ("cpu") where JAX runs on the CPU
    (the fastest there: docs/performance.md), Warp on an accelerator (it renders, and is faster
    than MJX's JAX backend), JAX where Warp is not installed."""
    del obs_type
    import jax

    if jax.default_backend() == "cpu":
        return "cpu"
    try:
        import warp  # noqa: F401
    except ImportError:
        return "jax"
    return "warp"


def check_choice(task: str, obs_type: str, impl: str | None) -> str:
    """The canonical task name; raises ValueError for an unknown task, obs_type or impl, or pixels
    on MJX's JAX backend. `impl=None` (the default backend) is accepted."""
    name = canonical_task(task)
    if obs_type not in OBS_TYPES:
        raise ValueError(f"obs_type must be one of {OBS_TYPES}, got {obs_type!r}")
    if impl is not None and impl not in IMPLS:
        raise ValueError(f"impl must be one of {IMPLS} (or None: mjx_envs.default_impl()), "
                         f"got {impl!r}")
    if obs_type == "pixels" and impl == "jax":
        raise ValueError("obs_type='pixels' needs impl='cpu' or 'warp': MJX's JAX backend cannot "
                         "render (Warp renders for both)")
    return name
