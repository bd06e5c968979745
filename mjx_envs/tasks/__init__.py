"""One module per task; `TASK_CLASSES` maps Meta-World names to env classes."""

from mjx_envs.tasks.bin_picking import BinPicking
from mjx_envs.tasks.button_press_topdown import ButtonPressTopdown
from mjx_envs.tasks.door_open import DoorOpen
from mjx_envs.tasks.door_unlock import DoorUnlock
from mjx_envs.tasks.drawer_close import DrawerClose
from mjx_envs.tasks.drawer_open import DrawerOpen
from mjx_envs.tasks.hammer import Hammer
from mjx_envs.tasks.peg_insert_side import PegInsertSide
from mjx_envs.tasks.pick_place import PickPlace
from mjx_envs.tasks.push import Push
from mjx_envs.tasks.reach import Reach
from mjx_envs.tasks.window_close import WindowClose
from mjx_envs.tasks.window_open import WindowOpen

TASK_CLASSES = {cls.spec.name: cls for cls in (DrawerOpen, DrawerClose, ButtonPressTopdown,
                                               WindowClose, DoorOpen, DoorUnlock, BinPicking,
                                               Hammer, WindowOpen, Reach, PickPlace,
                                               PegInsertSide, Push)}

from mjx_envs.names import TASKS  # noqa: E402

assert tuple(TASK_CLASSES) == TASKS, "mjx_envs.names.TASKS must list TASK_CLASSES in order"
