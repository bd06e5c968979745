"""The task registry: one line per task, read by everything that lists or looks up tasks.

An entry names the task, its id (its row in task embeddings), its env class in
`mjx_envs/tasks/`, Meta-World's scripted policy for it (`metaworld.policies`; `priors.experts`
registers its JAX port under the same name) and its horizon in env steps. Imports nothing
heavy: command lines check task names before MuJoCo loads.

Adding a task: its module in `mjx_envs/tasks/` (the env class and its `TaskSpec`), its line
here (the next free id), and the port of its scripted policy in `priors/experts.py`.
"""

from __future__ import annotations

import dataclasses
import importlib


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    """One registered task."""

    name: str     # Meta-World's name without the -v3 suffix
    id: int       # index in task embeddings: the paper's eight 0-7, MT10's others 8-12, then new
    env: str      # "module:Class" under mjx_envs.tasks
    policy: str   # Meta-World's scripted policy class; priors.experts ports it under this name
    horizon: int = 125  # env steps per episode (Meta-World's max_path_length for the task)


# In this order `mjx_envs.TASKS` lists them (and commands iterate them by default).
REGISTRY: tuple[TaskEntry, ...] = (
    TaskEntry("drawer-open", 5, "drawer_open:DrawerOpen", "SawyerDrawerOpenV3Policy"),
    TaskEntry("drawer-close", 4, "drawer_close:DrawerClose", "SawyerDrawerCloseV3Policy"),
    TaskEntry("button-press-topdown", 1, "button_press_topdown:ButtonPressTopdown",
              "SawyerButtonPressTopdownV3Policy", horizon=175),
    TaskEntry("window-close", 7, "window_close:WindowClose", "SawyerWindowCloseV3Policy"),
    TaskEntry("door-open", 2, "door_open:DoorOpen", "SawyerDoorOpenV3Policy"),
    TaskEntry("door-unlock", 3, "door_unlock:DoorUnlock", "SawyerDoorUnlockV3Policy"),
    TaskEntry("bin-picking", 0, "bin_picking:BinPicking", "SawyerBinPickingV3Policy",
              horizon=175),
    TaskEntry("hammer", 6, "hammer:Hammer", "SawyerHammerV3Policy"),
    TaskEntry("window-open", 12, "window_open:WindowOpen", "SawyerWindowOpenV3Policy"),
    TaskEntry("reach", 8, "reach:Reach", "SawyerReachV3Policy"),
    TaskEntry("pick-place", 10, "pick_place:PickPlace", "SawyerPickPlaceV3Policy"),
    TaskEntry("peg-insert-side", 11, "peg_insert_side:PegInsertSide",
              "SawyerPegInsertionSideV3Policy", horizon=150),
    TaskEntry("push", 9, "push:Push", "SawyerPushV3Policy"),
)


def env_class(entry: TaskEntry) -> type:
    """The entry's env class (imports its module, and so MuJoCo and JAX)."""
    module, cls = entry.env.split(":")
    return getattr(importlib.import_module(f"mjx_envs.tasks.{module}"), cls)


__all__ = ["TaskEntry", "REGISTRY", "env_class"]
