"""The env core: a Franka Panda doing a Meta-World task, as a pure, Brax-style MJX env.

One `FrankaTaskEnv` is one env: `reset(key) -> State`, `step(state, action) -> State`, both pure
and jit/vmap-safe; batching is `jax.vmap`. Each task subclasses it and fills in five hooks
(`sample_task`, `init_qpos`, `object_obs`, `goal_pos`, `evaluate_state`, Meta-World's name for
it), ported from the task's `metaworld/envs/sawyer_*_v3.py`.

Conventions kept from Meta-World (`metaworld/sawyer_xyz_env.py`):
- action: 4 floats in [-1, 1]; `a[:3] * 0.01` moves the hand target (a mocap body welded to the
  hand) clipped to the task's hand box, `a[3]` closes (+1) / opens (-1) the gripper; one step is 5
  substeps of 2.5 ms.
- observation: 39 floats `[hand(3), gripper(1), obj1 pos+quat(7), obj2 pos+quat(7), previous
  step's [0:18], goal(3)]`.
- reward: the task's v2 dense reward; `metrics["success"]` the 0/1 success flag. Episodes never
  terminate on their own (time limits are a wrapper's business).
"""

from __future__ import annotations

import abc

import dataclasses
import os
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

from mjx_envs.names import ACTION_SIZE, IMPLS, OBS_SIZE  # noqa: F401  (re-exported)

ASSETS = os.path.join(os.path.dirname(__file__), "assets")


class _LazyMjx:
    """`mujoco.mjx`, imported on first use: importing it loads MJX's Warp kernels (~4 s on a
    2-core CPU), which envs on MuJoCo's C engine never touch."""

    def __getattr__(self, name: str):
        from mujoco import mjx as module

        return getattr(module, name)


mjx = _LazyMjx()

ACTION_SCALE = 0.01  # metres of hand-target motion per unit action
N_SUBSTEPS = 5
FINGER_TRAVEL = 0.04  # each Panda finger slides 0..4 cm
# Meta-World's global hand box (SawyerXYZEnv._HAND_SPACE).
HAND_SPACE = ((-0.525, 0.348, -0.0525), (0.525, 1.025, 0.7))
HAND_QUAT = (0.0, 1.0, 0.0, 0.0)  # fingers down, closing along world y as Meta-World's
ARM_HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
# Above this |qvel| (m/s or rad/s) the physics has blown up.
DIVERGENCE_QVEL = 1e3
METRIC_KEYS = ("success", "near_object", "grasp_success", "grasp_reward", "in_place_reward",
               "obj_to_target", "unscaled_reward", "diverged")


@struct.dataclass
class State:
    """One env's state. `data` is the MJX data; `info["task"]` the reset's random task draw."""

    data: Any  # mjx.Data, or mjx_envs.cpu.CpuData for impl="cpu"
    obs: jax.Array
    reward: jax.Array
    done: jax.Array
    metrics: dict[str, jax.Array]
    info: dict[str, Any]


@dataclasses.dataclass(frozen=True)
class TaskSpec:
    """Static description of one task (the numbers of its Meta-World `__init__`)."""

    name: str
    xml: str
    hand_init: tuple[float, float, float]
    hand_low: tuple[float, float, float]
    hand_high: tuple[float, float, float]
    obj_low: tuple[float, ...]
    obj_high: tuple[float, ...]
    # Contacts per world: sizes Warp's contact buffer and, through `njmax`, its constraint rows.
    # At least twice the peak that `python -m experiments.physics_limits` measured over expert,
    # noisy-expert and random episodes (docs/performance.md), headroom for an exploring agent.
    max_contacts: int = 16


GRAPH_MODES = ("NONE", "JAX", "WARP", "WARP_STAGED", "WARP_STAGED_EX")


def warp_graph_mode(impl: str):
    """The CUDA graph mode of MJX's Warp calls: FAC_WARP_GRAPH_MODE (one of GRAPH_MODES) where
    set (`fac_jax.gpu_capture` sets it for `fac sweep` on a GPU), else None (MJX's default:
    WARP on a GPU, JAX on a CPU)."""
    name = os.environ.get("FAC_WARP_GRAPH_MODE", "")
    if impl != "warp" or not name:
        return None
    if name not in GRAPH_MODES:
        raise ValueError(f"FAC_WARP_GRAPH_MODE={name!r}: must be one of {GRAPH_MODES}")
    import warp

    return warp.JaxCallableGraphMode[name]


class MjxPhysics:
    """MJX's backends ("jax", "warp") behind the interface the tasks use: `make_data()`,
    `forward(data)`, `step(data, nstep)`; `mjx_envs.cpu.CpuPhysics` is the C engine's."""

    def __init__(self, m: mujoco.MjModel, impl: str, *, naconmax: int, njmax: int):
        # this process's device: MJX's default, jax.devices()[0], belongs to process 0 under
        # jax.distributed, and a model there cannot be closed over by other processes
        self.device = jax.local_devices()[0]
        self.impl = impl
        self.mj_model = m
        try:
            self.mx = mjx.put_model(m, device=self.device, impl=impl,
                                    graph_mode=warp_graph_mode(impl))
        except NotImplementedError as e:  # e.g. the puck tasks' cylinder-box contacts
            raise ValueError(f"MJX's {impl!r} backend cannot simulate this task ({e}); use "
                             "impl='cpu' or 'warp'") from None
        self._sizes = dict(naconmax=naconmax, njmax=njmax) if impl == "warp" else {}

    def make_data(self) -> mjx.Data:
        return mjx.make_data(self.mj_model, device=self.device, impl=self.impl, **self._sizes)

    def forward(self, data: mjx.Data) -> mjx.Data:
        return mjx.forward(self.mx, data)

    def step(self, data: mjx.Data, nstep: int) -> mjx.Data:
        return jax.lax.fori_loop(0, nstep, lambda _, d: mjx.step(self.mx, d), data)


def task_metrics(reward, *, success, near_object, grasp_success, grasp_reward, in_place_reward,
                 obj_to_target) -> dict[str, jax.Array]:
    """A task's `evaluate_state` metrics: Meta-World's info terms as float32, success as 0./1."""
    f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
    return {"success": f(success), "near_object": f(near_object),
            "grasp_success": f(grasp_success), "grasp_reward": f(grasp_reward),
            "in_place_reward": f(in_place_reward), "obj_to_target": f(obj_to_target),
            "unscaled_reward": f(reward)}


def force_grip_ctrl(env: "FrankaTaskEnv", close: jax.Array) -> jax.Array:
    """Controls for a task with assets/force_grip.xml (a Meta-World-like force grip; tasks
    use it as their `_gripper_ctrl`): the Panda's position actuators hold the fingers open,
    the lagged `grip_*` actuators get the effort."""
    m = env.mj_model
    ctrl = jnp.zeros(m.nu, jnp.float32).at[jnp.array(env._finger_act)].set(FINGER_TRAVEL)
    grip = jnp.array([m.actuator("grip_left").id, m.actuator("grip_right").id])
    return ctrl.at[grip].set(jnp.asarray(close, jnp.float32))


def where_state(cond: jax.Array, new: State, old: State) -> State:
    """`new` where cond else `old`, per env. MJX data merges through `Data.where`, which leaves
    the fields Warp shares across worlds alone (a plain tree-map would batch them)."""
    pick = lambda a, b: jnp.where(cond, a, b)  # noqa: E731
    return State(data=old.data.where(cond, new.data), obs=pick(new.obs, old.obs),
                 reward=pick(new.reward, old.reward), done=pick(new.done, old.done),
                 metrics=jax.tree.map(pick, new.metrics, old.metrics),
                 info=jax.tree.map(pick, new.info, old.info))


class FrankaTaskEnv(abc.ABC):
    """Base class of the Franka Meta-World tasks; see the module docstring. A task subclass
    implements the five abstract hooks."""

    spec: ClassVar[TaskSpec]

    def __init__(self, *, impl: str = "jax", solver_iterations: int | None = None,
                 ls_iterations: int | None = None, max_worlds: int = 4096):
        """Builds the MJX model.

        Args:
          impl: physics backend: "cpu" (MuJoCo's C engine), or MJX's "jax" or "warp".
          solver_iterations / ls_iterations: override the scene's constraint-solver budget.
          max_worlds: Warp only: contact buffers are sized for this many vmapped worlds.
        """
        if impl not in IMPLS:
            raise ValueError(f"impl must be one of {IMPLS}, got {impl!r}")
        if max_worlds < 1:
            raise ValueError(f"max_worlds must be >= 1, got {max_worlds}")
        self.impl = impl
        self.max_worlds = max_worlds
        m = mujoco.MjModel.from_xml_path(os.path.join(ASSETS, self.spec.xml))
        if solver_iterations is not None:
            m.opt.iterations = int(solver_iterations)
        if ls_iterations is not None:
            m.opt.ls_iterations = int(ls_iterations)
        self.tune_model(m)
        self.mj_model = m
        self._ids = {
            "mw_hand": m.body("mw_hand").id,
            "left_tip": m.site("left_tip").id,
            "right_tip": m.site("right_tip").id,
            "left_finger": m.body("left_finger").id,
            "right_finger": m.body("right_finger").id,
        }
        self._finger_act = (m.actuator("finger_left").id, m.actuator("finger_right").id)
        self.mocap_low = np.maximum(np.array(self.spec.hand_low), HAND_SPACE[0]).astype(np.float32)
        self.mocap_high = np.minimum(np.array(self.spec.hand_high), HAND_SPACE[1]).astype(np.float32)
        self._qpos_settled, self.init_tcp = self._settle_hand()
        if impl == "cpu":
            from mjx_envs.cpu import CpuPhysics
            self.physics = CpuPhysics(m)
        else:
            self.physics = MjxPhysics(m, impl, naconmax=self.spec.max_contacts * max_worlds,
                                      njmax=self.njmax)
        self._data0 = self.physics.make_data()

    # ----------------------------------------------------------------- task hooks (abstract)
    @abc.abstractmethod
    def sample_task(self, key: jax.Array) -> dict[str, jax.Array]:
        """Random reset draw (object position, target) as a dict of arrays."""
        raise NotImplementedError

    @abc.abstractmethod
    def init_qpos(self, qpos: jax.Array, task: dict[str, jax.Array]) -> jax.Array:
        """Writes the task's object joints into the settled arm's qpos."""
        raise NotImplementedError

    @abc.abstractmethod
    def object_obs(self, data: mjx.Data, task: dict[str, jax.Array]) -> jax.Array:
        """14 floats: object 1 pos+quat, object 2 pos+quat (zeros where Meta-World has none)."""
        raise NotImplementedError

    @abc.abstractmethod
    def goal_pos(self, task: dict[str, jax.Array]) -> jax.Array:
        """The goal position the observation ends with."""
        raise NotImplementedError

    @abc.abstractmethod
    def evaluate_state(self, data: mjx.Data, obs: jax.Array, action: jax.Array,
                       task: dict[str, jax.Array]) -> tuple[jax.Array, dict[str, jax.Array]]:
        """(v2 dense reward, metrics with every key of METRIC_KEYS but "diverged")."""
        raise NotImplementedError

    def tune_model(self, m: mujoco.MjModel) -> None:
        """Task hook: adjusts the compiled model in place before anything uses it (the hand
        settling, the backends). Default: nothing."""
        del m

    # ----------------------------------------------------------------- public API
    @property
    def observation_size(self) -> int:
        return OBS_SIZE

    @property
    def action_size(self) -> int:
        return ACTION_SIZE

    @property
    def horizon(self) -> int:
        """Env steps per episode: the task's registry entry's."""
        from mjx_envs.names import task_entry

        return task_entry(self.spec.name).horizon

    def reset(self, key: jax.Array) -> State:
        """Fresh episode: arm settled at the task's hand start, objects at a random draw."""
        task = self.sample_task(key)
        data = self._data0.replace(
            qpos=self.init_qpos(jnp.asarray(self._qpos_settled), task),
            qvel=jnp.zeros_like(self._data0.qvel),
            mocap_pos=jnp.asarray([self.spec.hand_init], jnp.float32),
            mocap_quat=jnp.asarray([HAND_QUAT], jnp.float32),
            ctrl=self._gripper_ctrl(jnp.float32(-1.0)),
        )
        data = self.physics.forward(data)
        current = self._obs18(data, task)
        obs = jnp.concatenate([current, current, self.goal_pos(task)])
        _, metrics = self.evaluate_state(data, obs, jnp.zeros(ACTION_SIZE), task)
        metrics = {k: jnp.zeros((), jnp.float32) for k in METRIC_KEYS} | {
            "success": metrics["success"]}
        return State(data=data, obs=obs, reward=jnp.zeros((), jnp.float32),
                     done=jnp.zeros((), jnp.float32), metrics=metrics, info={"task": task})

    def step(self, state: State, action: jax.Array) -> State:
        """One Meta-World step. A diverged simulation keeps its last good state, gets reward 0
        and done=1 with metrics["diverged"]=1, so no NaN reaches observations."""
        action = jnp.asarray(action)
        if action.shape != (ACTION_SIZE,):
            raise ValueError(f"action must have shape ({ACTION_SIZE},) for one env (vmap for "
                             f"batches), got {action.shape}")
        a = jnp.clip(action, -1.0, 1.0)
        a = jnp.where(jnp.isfinite(a), a, 0.0)
        task = state.info["task"]
        prev = state.data
        mocap = jnp.clip(prev.mocap_pos[0] + a[:3] * ACTION_SCALE, self.mocap_low,
                         self.mocap_high)
        data = prev.replace(mocap_pos=prev.mocap_pos.at[0].set(mocap),
                            ctrl=self._gripper_ctrl(a[3]))
        data = self.physics.step(data, N_SUBSTEPS)
        diverged = ~(jnp.all(jnp.isfinite(data.qpos)) & jnp.all(jnp.isfinite(data.qvel))
                     & (jnp.max(jnp.abs(data.qvel)) < DIVERGENCE_QVEL))
        current = self._obs18(data, task)
        obs = jnp.concatenate([current, state.obs[:18], self.goal_pos(task)])
        reward, metrics = self.evaluate_state(data, obs, a, task)
        keep = lambda new, old: jnp.where(diverged, old, new)  # noqa: E731
        data = data.where(diverged, prev)
        obs = keep(obs, state.obs)
        metrics = {k: keep(jnp.asarray(v, jnp.float32), jnp.zeros((), jnp.float32))
                   for k, v in metrics.items()}
        metrics["diverged"] = diverged.astype(jnp.float32)
        return state.replace(data=data, obs=obs, reward=keep(reward, 0.0).astype(jnp.float32),
                             done=diverged.astype(jnp.float32), metrics=metrics)

    # ----------------------------------------------------------------- helpers
    def qpos_adr(self, joint: str) -> int:
        """The qpos address of one of the model's joints (by name)."""
        m = self.mj_model
        return int(m.jnt_qposadr[m.joint(joint).id])

    def uniform_object_draw(self, key: jax.Array) -> jax.Array:
        """Meta-World's object placement: uniform in the task's box (spec.obj_low, obj_high),
        float32 [3]."""
        low, high = np.array(self.spec.obj_low), np.array(self.spec.obj_high)
        return jax.random.uniform(key, (3,), minval=low, maxval=high).astype(jnp.float32)

    def hand_pos(self, data: mjx.Data) -> jax.Array:
        """Meta-World's `hand` point (obs[0:3])."""
        return data.xpos[self._ids["mw_hand"]]

    def tcp_center(self, data: mjx.Data) -> jax.Array:
        """Midpoint of the two fingertips (Meta-World's `tcp_center`)."""
        return 0.5 * (data.site_xpos[self._ids["left_tip"]] + data.site_xpos[self._ids["right_tip"]])

    def finger_pos(self, data: mjx.Data) -> tuple[jax.Array, jax.Array]:
        """(left, right) finger body positions, the roles of Meta-World's leftpad/rightpad."""
        return data.xpos[self._ids["left_finger"]], data.xpos[self._ids["right_finger"]]

    def _obs18(self, data: mjx.Data, task: dict[str, jax.Array]) -> jax.Array:
        gap = jnp.linalg.norm(data.site_xpos[self._ids["left_tip"]]
                              - data.site_xpos[self._ids["right_tip"]])
        gripper = jnp.clip(gap / (2 * FINGER_TRAVEL), 0.0, 1.0)
        return jnp.concatenate([self.hand_pos(data), gripper[None], self.object_obs(data, task)])

    def _gripper_ctrl(self, close: jax.Array) -> jax.Array:
        """close in [-1, 1] -> finger targets past both ends of travel, so the fingers squeeze
        (or open) with force, like Meta-World's position actuators driven to +-1."""
        target = 0.5 * FINGER_TRAVEL * (1.0 - 2.0 * close)  # +1 -> -0.02, -1 -> 0.06
        ctrl = jnp.zeros(self.mj_model.nu, jnp.float32)
        return ctrl.at[jnp.array(self._finger_act)].set(target)

    @property
    def njmax(self) -> int:
        """Constraint rows per world in Warp's buffers."""
        m = self.mj_model
        # weld rows + joint limits + pyramidal contact rows (2 * (condim - 1) per contact).
        return int(6 * m.neq + m.njnt + 6 * self.spec.max_contacts + 8)

    def _settle_hand(self) -> tuple[np.ndarray, np.ndarray]:
        """Meta-World's `_reset_hand`: 50 steps holding the hand target at `hand_init` with the
        gripper open. Done once on the CPU; every reset starts from the result."""
        m = self.mj_model
        d = mujoco.MjData(m)
        d.qpos[:7] = ARM_HOME
        d.qpos[7:9] = FINGER_TRAVEL
        mujoco.mj_forward(m, d)
        # Bring the hand target from the home pose to the start in 1 cm moves, then settle.
        start = d.xpos[self._ids["mw_hand"]].copy()
        goal = np.array(self.spec.hand_init)
        n = max(1, int(np.ceil(np.linalg.norm(goal - start) / ACTION_SCALE)))
        ctrl = np.asarray(self._gripper_ctrl(jnp.float32(-1.0)))
        d.mocap_quat[0] = HAND_QUAT
        for k in range(1, n + 51):
            d.mocap_pos[0] = start + (goal - start) * min(k, n) / n
            d.ctrl[:] = ctrl
            mujoco.mj_step(m, d, nstep=N_SUBSTEPS)
        mujoco.mj_forward(m, d)
        err = np.linalg.norm(d.xpos[self._ids["mw_hand"]] - goal)
        if err > 5e-3:
            raise RuntimeError(f"{self.spec.name}: hand did not reach its start {goal} "
                               f"(error {err:.4f} m)")
        tcp = 0.5 * (d.site_xpos[self._ids["left_tip"]] + d.site_xpos[self._ids["right_tip"]])
        qpos = d.qpos.copy().astype(np.float32)
        return qpos, tcp.astype(np.float32)
