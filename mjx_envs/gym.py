"""The tasks behind Gymnasium's API (opt-in: `mjx_envs` itself never imports gymnasium).

    import gymnasium, mjx_envs.gym                   # importing registers fac_jax/<task>-v0
    envs = gymnasium.make_vec("fac_jax/drawer-open-v0", num_envs=8)      # or mjx_envs.gym.make_vec
    obs, info = envs.reset(seed=0)                   # float32 [8, 39]
    obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())

`TaskVectorEnv` is a `gymnasium.vector.VectorEnv` over one `mjx_envs.make_vec` VecEnv: numpy in
and out, the JAX state and the reset key held inside (this is the edge where state lives),
reset and step jitted once per instance. Defaults are Meta-World's, not the paper's: one env
step per agent step (`action_repeat=1`) and episodes truncated after the task's horizon (125
steps, 175 for bin-picking and button-press-topdown), as Meta-World's `max_path_length`. Every
other `mjx_envs.make_vec` option passes through (`obs_type="pixels"`: uint8 [n, 84, 84, 3 *
frame_stack], `impl`, `frame_stack`, `horizon`, ...); `max_episode_steps` (Gymnasium's name)
sets the horizon in agent steps.

Episode ends: the tasks never terminate, so `terminated` is always False; `truncated` is True
at the time limit and also where the physics diverged (`info["diverged"]` tells which): the
episode was cut short for a reason outside the task, and the last good state it keeps is not
terminal, so bootstrapping from it stays right. `info` holds Meta-World's info terms (`success`
0./1., `near_object`, `grasp_success`, ...) and `diverged` every call, float64 arrays with
`_key` masks, as `gymnasium.vector.SyncVectorEnv` batches Meta-World's float infos.

Autoreset (`autoreset_mode`, see https://farama.org/Vector-Autoreset-Mode), as SyncVectorEnv:
- `NEXT_STEP` (default): the step that ends an episode returns its last observation; the next
  step() resets those envs and ignores their actions (reward 0, terminated/truncated False,
  the reset's info).
- `SAME_STEP`: the ending step returns the new episode's first observation and info, the old
  one's last in `info["final_obs"]` (object array, None for envs still running) and
  `info["final_info"]`, with masks `_final_obs` / `_final_info`; these keys appear only on
  steps where some episode ended.
Both modes play the same episodes for the same seed and actions (next-step adds the reset
calls). `DISABLED` is not offered: the VecEnv always resets finished envs.

`render()` (with `render_mode="rgb_array"`) returns a tuple of uint8 [render_size,
render_size, 3] frames, one per env, as Gymnasium's vector envs do (its vector `RecordVideo`
tiles them): the corner camera drawn by Warp's renderer (built on the first call) from the
state of the observation last returned, so in next-step mode an episode's last frame shows.
`TaskEnv` is one env as a `gymnasium.Env` (what `gymnasium.make` and `check_env` use).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import jax
import jax.numpy as jnp
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

import mjx_envs
from mjx_envs.base import ACTION_SIZE, METRIC_KEYS, N_SUBSTEPS, State, where_state
from mjx_envs.pixels import Renderer
from mjx_envs.vec import VecEnv

NAMESPACE = "fac_jax"
VERSION = 0
INFO_KEYS = METRIC_KEYS  # Meta-World's info terms, and "diverged"
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
RENDER_MODES = ("rgb_array",)


def env_id(task: str) -> str:
    """'drawer-open' -> 'fac_jax/drawer-open-v0'."""
    return f"{NAMESPACE}/{mjx_envs.canonical_task(task)}-v{VERSION}"


# ---------------------------------------------------------------- pure core (jitted)
def reset_info(state: State) -> dict[str, jax.Array]:
    """Info of envs whose episode just started: the info terms at 0, success of the first state."""
    success = state.info["running_success"]
    return {k: jnp.zeros_like(success) for k in INFO_KEYS} | {"success": success}


def make_reset(venv: VecEnv):
    """key -> (state, {"obs", "info"})."""
    def reset(key: jax.Array):
        state = venv.reset(key)
        return state, {"obs": state.obs, "info": reset_info(state)}
    return reset


def make_step(venv: VecEnv, mode: AutoresetMode, keep_final_data: bool):
    """(state, actions, pending) -> (state, outputs) under one autoreset mode. `pending` (bool
    [n]) marks envs whose episode ended on the previous call (next-step mode; all False in
    same-step mode): the VecEnv already reset them, so they keep that fresh state and their
    action is ignored. With keep_final_data (next-step mode, rendering), outputs["data"] is the
    physics data of the observations returned."""
    same_step = mode == AutoresetMode.SAME_STEP

    def step(state: State, actions: jax.Array, pending: jax.Array):
        stepped, final_data = venv.step_with_final_data(state, actions)
        new = stepped if same_step else jax.vmap(where_state)(pending, state, stepped)
        ended = (stepped.done > 0) & ~pending
        last = {k: stepped.metrics[k] for k in INFO_KEYS}
        fresh = reset_info(new)
        started = ended if same_step else pending
        out = {"reward": jnp.where(pending, 0.0, stepped.reward), "ended": ended,
               "info": {k: jnp.where(started, fresh[k], last[k]) for k in INFO_KEYS}}
        if same_step:
            return new, out | {"obs": new.obs, "final_obs": stepped.info["final_obs"],
                               "final_info": last}
        show = ended.reshape(ended.shape + (1,) * (new.obs.ndim - 1))
        out["obs"] = jnp.where(show, stepped.info["final_obs"], new.obs)
        if keep_final_data:
            out["data"] = jax.vmap(lambda e, last_d, d: d.where(e, last_d))(
                ended, final_data, new.data)
        return new, out

    return step


# ---------------------------------------------------------------- numpy info layout
def batched_info(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Gymnasium's vector info: each key a float64 array, with its `_key` mask (every env
    reports every key)."""
    info = {}
    for k, v in values.items():
        info[k] = np.asarray(v, np.float64)
        info[f"_{k}"] = np.ones(len(v), np.bool_)
    return info


def final_infos(ended: np.ndarray, final_obs: np.ndarray,
                final_info: dict[str, np.ndarray]) -> dict[str, Any]:
    """What SyncVectorEnv's same-step mode adds for the envs that `ended`: `final_obs` (object
    array, None elsewhere), `final_info` (each key 0 elsewhere, with `_key` masks) and the
    masks `_final_obs`, `_final_info`."""
    obs = np.full(len(ended), None, dtype=object)
    info: dict[str, np.ndarray] = {}
    for i in np.flatnonzero(ended):
        obs[i] = final_obs[i]
    for k, v in final_info.items():
        info[k] = np.where(ended, np.asarray(v, np.float64), 0.0)
        info[f"_{k}"] = ended.copy()
    return {"final_obs": obs, "_final_obs": ended.copy(), "final_info": info,
            "_final_info": ended.copy()}


def check_actions(actions, num_envs: int) -> np.ndarray:
    """Actions as float32 [num_envs, 4], or a ValueError naming what to fix. Finite values out
    of [-1, 1] are clipped by the env (Meta-World's convention); NaN and inf are refused."""
    a = np.asarray(actions)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"actions must be numbers in [-1, 1], got dtype {a.dtype}")
    if a.shape != (num_envs, ACTION_SIZE):
        raise ValueError(f"actions must have shape ({num_envs}, {ACTION_SIZE}) (num_envs, "
                         f"action size), got {a.shape}")
    a = a.astype(np.float32)
    if not np.isfinite(a).all():
        bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
        raise ValueError(f"actions must be finite, got NaN or inf for env(s) {bad}")
    return a


def _check_options(task: str, num_envs: int, autoreset_mode, render_mode, render_size: int,
                   impl: str | None, obs_type: str) -> AutoresetMode:
    """Checks what make_vec does not, before anything is built; returns the autoreset mode."""
    mjx_envs.canonical_task(task)
    if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
    try:
        mode = AutoresetMode(autoreset_mode)
    except ValueError:
        mode = None
    if mode not in AUTORESET_MODES:
        raise ValueError(f"autoreset_mode must be one of {[m.value for m in AUTORESET_MODES]} "
                         f"(or gymnasium.vector.AutoresetMode members), got {autoreset_mode!r}")
    if render_mode not in (None,) + RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {RENDER_MODES}, got "
                         f"{render_mode!r}")
    if not isinstance(render_size, int) or render_size < 1:
        raise ValueError(f"render_size must be a positive int, got {render_size!r}")
    if render_mode is not None and (impl or mjx_envs.default_impl(obs_type)) == "jax":
        raise ValueError("render_mode='rgb_array' needs impl='cpu' or 'warp': MJX's JAX "
                         "backend cannot render")
    return mode


def _horizon(max_episode_steps, action_repeat: int, horizon) -> int:
    """Gymnasium's max_episode_steps (agent steps) as make_vec's horizon (env steps)."""
    if horizon is not None:
        raise ValueError("pass horizon (env steps) or max_episode_steps (agent steps), not both")
    if not isinstance(max_episode_steps, int) or max_episode_steps < 1:
        raise ValueError(f"max_episode_steps must be a positive int, got {max_episode_steps!r}")
    return max_episode_steps * action_repeat


def _observation_space(venv: VecEnv) -> spaces.Box:
    if venv.obs_type == "pixels":
        return spaces.Box(0, 255, venv.observation_shape, np.uint8)
    return spaces.Box(-np.inf, np.inf, venv.observation_shape, np.float32)


def _to_numpy(tree):
    """Host copies (writable, owned by the caller) of a tree of device arrays."""
    return jax.tree.map(np.array, jax.device_get(tree))


# ---------------------------------------------------------------- the stateful edge
class TaskVectorEnv(VectorEnv):
    """`num_envs` envs of `task` as a Gymnasium vector env (see the module docstring).

    Options: autoreset_mode (AutoresetMode.NEXT_STEP or SAME_STEP, or their values "NextStep",
    "SameStep"), render_mode (None or "rgb_array"), render_size (frame side in pixels),
    action_repeat (default 1), max_episode_steps (agent steps; or `horizon` in env steps), and
    the other options of `mjx_envs.make_vec`. Bad options raise a ValueError before anything is
    built or compiled.
    """

    def __init__(self, task: str, num_envs: int, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, render_size: int = 240, action_repeat: int = 1,
                 max_episode_steps: int | None = None, **kwargs):
        mode = _check_options(task, num_envs, autoreset_mode, render_mode, render_size,
                              kwargs.get("impl"), kwargs.get("obs_type", "state"))
        if max_episode_steps is not None:
            kwargs["horizon"] = _horizon(max_episode_steps, action_repeat, kwargs.get("horizon"))
        self.venv = mjx_envs.make_vec(task, num_envs, action_repeat=action_repeat, **kwargs)
        self.num_envs = num_envs
        self.autoreset_mode = mode
        self.render_mode = render_mode
        self.render_size = render_size
        step_s = N_SUBSTEPS * float(self.venv.task_env.mj_model.opt.timestep) * action_repeat
        self.metadata = {"render_modes": list(RENDER_MODES), "render_fps": round(1 / step_s),
                         "autoreset_mode": mode}
        self.single_observation_space = _observation_space(self.venv)
        self.single_action_space = spaces.Box(-1.0, 1.0, (ACTION_SIZE,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._reset = jax.jit(make_reset(self.venv))
        self._step = jax.jit(make_step(self.venv, mode, keep_final_data=render_mode is not None))
        self._render = None  # jitted on the first render()
        self._state: State | None = None
        self._shown = None  # data of the observations returned, where it is not the state's
        self._pending = np.zeros(num_envs, np.bool_)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Every env starts a new episode. The same seed gives the same episodes; without one,
        the generator goes on (seeded at random on first use). Takes no options."""
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))
                                 or seed < 0):
            raise ValueError(f"seed must be a non-negative int or None (one seed for all "
                             f"{self.num_envs} envs), got {seed!r}")
        if options:
            raise ValueError(f"reset() takes no options, got {sorted(options)} (partial resets "
                             "through reset_mask belong to AutoresetMode.DISABLED, not offered)")
        super().reset(seed=None if seed is None else int(seed))
        key = jax.random.key(int(self.np_random.integers(2**32)))
        self._state, out = self._reset(key)
        self._pending = np.zeros(self.num_envs, np.bool_)
        self._shown = None
        out = _to_numpy(out)
        return out["obs"], batched_info(out["info"])

    def step(self, actions):
        """actions [num_envs, 4] -> (obs, reward float64, terminated, truncated, info)."""
        actions = check_actions(actions, self.num_envs)
        if self._state is None:
            raise ResetNeeded("call reset() before step()")
        self._state, out = self._step(self._state, jnp.asarray(actions),
                                      jnp.asarray(self._pending))
        final_obs = out.pop("final_obs", None)
        self._shown = out.pop("data", None)
        out = _to_numpy(out)
        ended = out["ended"]
        info = batched_info(out["info"])
        if final_obs is not None and ended.any():
            info |= final_infos(ended, np.array(final_obs), out["final_info"])
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._pending = ended.copy()
        return (out["obs"], out["reward"].astype(np.float64), np.zeros(self.num_envs, np.bool_),
                ended, info)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One uint8 [render_size, render_size, 3] frame per env; None (with a warning) when
        render_mode is None, as Gymnasium's envs do."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() draws nothing: make the env with "
                                  "render_mode='rgb_array'")
            return None
        if self._state is None:
            raise ResetNeeded("call reset() before render()")
        if self._render is None:
            renderer = Renderer(self.venv.task_env, self.num_envs, size=self.render_size)
            self._render = jax.jit(renderer.render_batch)
        data = self._state.data if self._shown is None else self._shown
        return tuple(np.array(self._render(data)))

    def close_extras(self, **kwargs) -> None:
        self._state = self._shown = self._render = None


class TaskEnv(gymnasium.Env):
    """One env of `task` as a `gymnasium.Env`: a TaskVectorEnv of one env in next-step mode, so
    a step() after an episode's end without reset() starts the next episode (reward 0). Takes
    TaskVectorEnv's options but autoreset_mode; `info` values are floats."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 80}

    def __init__(self, task: str, *, render_mode: str | None = None, **kwargs):
        if "autoreset_mode" in kwargs:
            raise ValueError("a single env has no autoreset_mode: call reset() when an "
                             "episode ends")
        self._vec = TaskVectorEnv(task, 1, render_mode=render_mode, **kwargs)
        self.observation_space = self._vec.single_observation_space
        self.action_space = self._vec.single_action_space
        self.metadata = {k: v for k, v in self._vec.metadata.items() if k != "autoreset_mode"}
        self.render_mode = render_mode

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self._vec.reset(seed=seed, options=options)
        super().reset(seed=seed)  # Gymnasium's np_random, seeded as the vector env's
        return obs[0], _single(info)

    def step(self, action):
        a = np.asarray(action)
        if a.shape != (ACTION_SIZE,):
            raise ValueError(f"action must have shape ({ACTION_SIZE},), got {a.shape}")
        obs, reward, terminated, truncated, info = self._vec.step(a[None])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _single(info)

    def render(self) -> np.ndarray | None:
        frames = self._vec.render()
        return None if frames is None else frames[0]

    def close(self) -> None:
        self._vec.close()


def _single(info: dict[str, np.ndarray]) -> dict[str, float]:
    return {k: float(v[0]) for k, v in info.items() if not k.startswith("_")}


# ---------------------------------------------------------------- registration
def make_vec(task: str, num_envs: int, **kwargs) -> TaskVectorEnv:
    """`num_envs` envs of `task` as a Gymnasium vector env: `TaskVectorEnv(task, num_envs,
    **kwargs)`, what `gymnasium.make_vec("fac_jax/<task>-v0", num_envs)` calls."""
    return TaskVectorEnv(task, num_envs, **kwargs)


def register_envs() -> None:
    """Registers `fac_jax/<task>-v0` for every task in `mjx_envs.TASKS`: `gymnasium.make` gives
    a TaskEnv, `gymnasium.make_vec` a TaskVectorEnv. Ids already registered are left alone
    (gymnasium would warn and override), so calling it again does nothing."""
    for task in mjx_envs.TASKS:
        if env_id(task) not in gymnasium.registry:
            gymnasium.register(env_id(task), entry_point="mjx_envs.gym:TaskEnv",
                               vector_entry_point="mjx_envs.gym:make_vec",
                               kwargs={"task": task})


# Gymnasium 1.x loads no plugin entry points (the "gymnasium.envs" group went in 1.0); packages
# register their envs when imported, as metaworld and ale_py do.
register_envs()
