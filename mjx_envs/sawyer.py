"""`make_sawyer_vec`: the original Meta-World Sawyer tasks (CPU MuJoCo, through the `metaworld`
package) behind `make_vec`'s VecEnv interface, so the same jitted FAC program trains on them.

    venv = mjx_envs.sawyer.make_sawyer_vec("drawer-close", 16)        # 16 Sawyer envs on the host
    init, iterate, evaluate = fac_jax.make_train(cfg, envs=(venv, eval_venv))

The envs live on the host and are STATEFUL: `reset`/`step` reach them through
`jax.experimental.io_callback(..., ordered=True)`, so they work inside `jax.jit` and
`lax.scan` and run in program order, but:
- only the newest State may be stepped. Each State carries a token (`State.data`, an int32
  scalar) that the host checks: stepping an older State (a stale copy, a checkpoint of an
  earlier run) raises, since the simulators have moved on;
- they cannot be vmapped (over seeds or runs): that raises a ValueError at trace time;
- each reset/step leaves the device: fine on a CPU, slow next to a GPU.

Semantics as `make_vec` (state obs only): one agent step is `action_repeat` Meta-World steps
(reward summed, success = any step's, the other metrics the last step's), episodes are cut
after `horizon` env steps (default: our port's, 125, or 175 for button-press-topdown and
bin-picking), finished envs reset inside `step`, with the true last observation in
`info["final_obs"]` and the episode's return / success in `info["episode_return"]` /
`info["episode_success"]`. Reward: Meta-World's v2 dense reward; `metrics["success"]`:
Meta-World's `info["success"]`; observations: the 39 Meta-World floats with the goal visible
(Meta-World's MT1 "goal observable" setting), the object / goal drawn afresh at every reset
(not frozen per task, as our MJX port). `reset(key)` reseeds every env from the key, so a key
gives the same episodes; auto-resets continue each env's own random stream.

Two adaptations to the installed stack (metaworld 3.0.0 on mujoco 3.17):
- weld constraints: Meta-World writes 11 numbers per weld row of `eq_data`; MuJoCo 3.17 rows
  hold 12 (the 12th marks a relative pose to recompute from qpos0). We write the same
  anchor / relative pose / torque scale into the first 11 and 0 into the 12th (pose given).
- divergence: a step whose velocities turn non-finite or exceed 1e3 ends the episode with
  reward 0 and `metrics["diverged"] = 1`, as our MJX envs do.
"""

from __future__ import annotations

import threading
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import io_callback

from mjx_envs.base import DIVERGENCE_QVEL, METRIC_KEYS, OBS_SIZE, State
from mjx_envs.batched import EpisodeSizes
from mjx_envs.names import ACTION_REPEAT, FRAME_STACK
from mjx_envs.vec import check_step_inputs
from mjx_envs.wrappers import episode_stats

_INFO_METRICS = tuple(k for k in METRIC_KEYS if k not in ("success", "diverged"))


def metaworld_tasks() -> tuple[str, ...]:
    """Names of Meta-World's v3 tasks (without the -v3 suffix)."""
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS
    return tuple(sorted(k[:-3] for k in ALL_V3_ENVIRONMENTS))


def canonical_metaworld_task(task: str) -> str:
    """'drawer-close' and 'drawer-close-v3' both -> 'drawer-close'; unknown names raise."""
    name = task[:-3] if task.endswith("-v3") else task
    known = metaworld_tasks()
    if name not in known:
        raise ValueError(f"unknown Meta-World task {task!r}; Meta-World's v3 tasks: "
                         f"{', '.join(known)}")
    return name


def default_horizon(task: str) -> int:
    """Env steps per episode: our port's horizon where the task is ported, else Meta-World's
    own path length (500)."""
    from mjx_envs.names import TASKS, task_entry
    name = canonical_metaworld_task(task)
    if name in TASKS:
        return task_entry(name).horizon
    from metaworld.sawyer_xyz_env import SawyerXYZEnv
    return int(SawyerXYZEnv.max_path_length)


def _fixed_welds(self) -> None:
    """Meta-World's mocap weld setup, written for MuJoCo's 12-number `eq_data` rows."""
    import mujoco
    m = self.model
    if m.nmocap == 0:
        return
    for i in range(m.neq):
        if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
            row = np.zeros(m.eq_data.shape[1])
            row[6] = -1.0   # relative orientation: identity quaternion (sign -1)
            row[10] = 5.0   # torque scale
            m.eq_data[i] = row  # anchor and relative position 0; [11] = 0: pose is given


_CLASSES: dict[str, type] = {}


def _env_class(name: str) -> type:
    """Meta-World's v3 class for `name` with the weld fix (one subclass per task)."""
    if name not in _CLASSES:
        from metaworld.env_dict import ALL_V3_ENVIRONMENTS
        base = ALL_V3_ENVIRONMENTS[name + "-v3"]
        _CLASSES[name] = type(base.__name__ + "Host", (base,),
                              {"reset_mocap_welds": _fixed_welds})
    return _CLASSES[name]


def make_metaworld_env(task: str, seed: int = 0, horizon: int | None = None):
    """One original Meta-World Sawyer env, goal observable, random object / goal at every
    reset (drawn from the env's own seeded generator)."""
    name = canonical_metaworld_task(task)
    env = _env_class(name)()
    env._partially_observable = False          # goal visible: obs[36:39]
    if "sawyer_observation_space" in env.__dict__:  # cached for the hidden-goal layout
        del env.__dict__["sawyer_observation_space"]
    env._set_task_called = True                # no benchmark Task: we draw our own resets
    env._freeze_rand_vec = False               # a fresh draw every reset
    env.seeded_rand_vec = True                 # ... from env.np_random (seeded below)
    env.max_path_length = int(default_horizon(name) if horizon is None else horizon)
    env.seed(int(seed))
    return env


class _SawyerBatch:
    """The host side: `num_envs` Meta-World envs, their step counts and last observations
    (the episode returns and successes are kept in JAX: `wrappers.episode_stats`)."""

    def __init__(self, task: str, num_envs: int, action_repeat: int, horizon: int, seed: int):
        self.envs = [make_metaworld_env(task, seed=seed * 100_003 + i, horizon=horizon)
                     for i in range(num_envs)]
        self.n, self.repeat, self.horizon, self.seed = num_envs, action_repeat, horizon, seed
        self.token = -1  # no reset yet
        self.lock = threading.Lock()
        self.obs = np.zeros((num_envs, OBS_SIZE), np.float32)
        self.steps = np.zeros(num_envs, np.int32)

    def _reset_one(self, i: int) -> np.ndarray:
        obs, _ = self.envs[i].reset()
        self.steps[i] = 0
        return np.asarray(obs, np.float32)

    def reset(self, seeds: np.ndarray) -> dict[str, np.ndarray]:
        with self.lock:
            for i, s in enumerate(np.asarray(seeds)):
                ss = np.random.SeedSequence([self.seed, int(s), i])
                self.envs[i].seed(int(ss.generate_state(1)[0]))
                self.obs[i] = self._reset_one(i)
            self.token = self.token + 1
            zero = np.zeros(self.n, np.float32)
            return {"token": np.int32(self.token), "obs": self.obs.copy(), "reward": zero,
                    "done": zero, "metrics": {k: zero for k in METRIC_KEYS},
                    "final_obs": self.obs.copy(), "steps": self.steps.copy(),
                    "truncation": zero}

    def step(self, token: np.ndarray, actions: np.ndarray) -> dict[str, Any]:
        with self.lock:
            if self.token < 0:
                raise RuntimeError("Sawyer env: step before reset")
            if int(token) != self.token:
                raise RuntimeError(
                    f"Sawyer env: stepping a stale State (token {int(token)}, the envs are at "
                    f"{self.token}). The Meta-World envs are stateful: only the State returned "
                    "by the latest reset/step may be stepped.")
            acts = np.asarray(actions, np.float64)
            acts = np.clip(np.where(np.isfinite(acts), acts, 0.0), -1.0, 1.0)
            n = self.n
            reward = np.zeros(n, np.float32)
            done = np.zeros(n, np.float32)
            trunc = np.zeros(n, np.float32)
            metrics = {k: np.zeros(n, np.float32) for k in METRIC_KEYS}
            final = np.zeros((n, OBS_SIZE), np.float32)
            for i, env in enumerate(self.envs):
                last = self.obs[i]
                for _ in range(self.repeat):
                    obs, r, _, _, info = env.step(acts[i])
                    self.steps[i] += 1
                    qvel = env.data.qvel
                    diverged = not (np.all(np.isfinite(qvel)) and np.all(np.isfinite(obs))
                                    and np.max(np.abs(qvel), initial=0.0) < DIVERGENCE_QVEL)
                    if diverged:
                        metrics["diverged"][i] = 1.0
                        done[i] = trunc[i] = 1.0
                        break
                    last = np.asarray(obs, np.float32)
                    reward[i] += float(r)
                    metrics["success"][i] = max(metrics["success"][i], float(info["success"]))
                    for k in _INFO_METRICS:
                        metrics[k][i] = float(info.get(k, 0.0))
                    if self.steps[i] >= self.horizon:
                        done[i] = trunc[i] = 1.0
                        break
                final[i] = last
                if done[i]:
                    self.obs[i] = self._reset_one(i)  # steps back to 0, as make_vec's merge
                else:
                    self.obs[i] = last
            self.token += 1
            return {"token": np.int32(self.token), "obs": self.obs.copy(), "reward": reward,
                    "done": done, "metrics": metrics, "final_obs": final,
                    "steps": self.steps.copy(), "truncation": trunc}

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _vmap_error(what: str) -> ValueError:
    return ValueError(
        f"Sawyer env {what}: the Meta-World envs are stateful host objects (ordered "
        "io_callback) and cannot be vmapped, e.g. over seeds or runs (make_train with "
        "runs=R, or jax.vmap(init/run)). Run each seed as its own program.")


class SawyerVecEnv(EpisodeSizes):
    """`num_envs` original Meta-World envs with `mjx_envs.VecEnv`'s interface, a
    `mjx_envs.BatchedEnv` (see module docstring). Build it with `make_sawyer_vec`."""

    impl = "metaworld"

    def __init__(self, task: str, num_envs: int, *, action_repeat: int, horizon: int,
                 frame_stack: int, seed: int):
        self.task = canonical_metaworld_task(task)
        self.num_envs = int(num_envs)
        self.action_repeat = int(action_repeat)
        self.horizon = int(horizon)
        self.frame_stack = int(frame_stack)
        self.obs_type = "state"
        self.seed = int(seed)
        self._host = _SawyerBatch(self.task, self.num_envs, self.action_repeat, self.horizon,
                                self.seed)
        n = self.num_envs
        f32 = lambda *s: jax.ShapeDtypeStruct(s, jnp.float32)  # noqa: E731
        self._out_spec = {
            "token": jax.ShapeDtypeStruct((), jnp.int32), "obs": f32(n, OBS_SIZE),
            "reward": f32(n), "done": f32(n), "metrics": {k: f32(n) for k in METRIC_KEYS},
            "final_obs": f32(n, OBS_SIZE),
            "steps": jax.ShapeDtypeStruct((n,), jnp.int32), "truncation": f32(n)}

    @property
    def observation_shape(self) -> tuple[int, ...]:
        return (OBS_SIZE,)

    @property
    def task_id(self) -> int:
        """`mjx_envs.task_id` of the task; AttributeError for a task outside TASK_IDS (the
        paper's and MT10's)."""
        import mjx_envs
        if self.task not in mjx_envs.TASK_IDS:
            raise AttributeError(f"Sawyer env of {self.task!r} has no task id: not one of "
                                 f"{', '.join(mjx_envs.TASK_IDS)}")
        return mjx_envs.task_id(self.task)

    def state_obs(self, state: State) -> jax.Array:
        """The 39-float state observation (`obs`)."""
        return state.obs

    def final_state_obs(self, state: State) -> jax.Array:
        """A finished episode's last observation (`info["final_obs"]`)."""
        return state.info["final_obs"]

    @property
    def envs(self) -> list:
        """The Meta-World env objects (host side; for inspection)."""
        return self._host.envs

    def _state(self, out: dict, rng: jax.Array, stats: dict) -> State:
        info = {k: out[k] for k in ("final_obs", "steps", "truncation")} | stats
        info["rng"] = rng
        return State(data=out["token"], obs=out["obs"], reward=out["reward"], done=out["done"],
                     metrics=out["metrics"], info=info)

    def reset(self, key: jax.Array) -> State:
        k_seed, k_rng = jax.random.split(key)
        seeds = jax.random.randint(k_seed, (self.num_envs,), 0, np.iinfo(np.int32).max)
        try:
            out = io_callback(self._host.reset, self._out_spec, seeds, ordered=True)
        except ValueError as e:
            if "vmap" in str(e):
                raise _vmap_error("reset") from e
            raise
        zero = jnp.zeros(self.num_envs, jnp.float32)
        stats = {k: zero for k in ("episode_return", "episode_success", "running_return",
                                   "running_success")}
        return self._state(out, jax.random.split(k_rng, self.num_envs), stats)

    def step(self, state: State, action: jax.Array) -> State:
        action = check_step_inputs(self.num_envs, state, action, "Sawyer env").astype(jnp.float32)
        try:
            out = io_callback(self._host.step, self._out_spec, state.data, action,
                              ordered=True)
        except ValueError as e:
            if "vmap" in str(e):
                raise _vmap_error("step") from e
            raise
        rng = jax.vmap(lambda k: jax.random.split(k)[0])(state.info["rng"])
        # Meta-World reports no success at reset
        stats = episode_stats(state.info, out["reward"], out["metrics"]["success"], out["done"],
                              jnp.zeros_like(out["done"]))
        return self._state(out, rng, stats)

    def close(self) -> None:
        self._host.close()


def make_sawyer_vec(task: str, num_envs: int, *, action_repeat: int = ACTION_REPEAT,
                    horizon: int | None = None, seed: int = 0, obs_type: str = "state",
                    frame_stack: int = FRAME_STACK) -> SawyerVecEnv:
    """`num_envs` original Meta-World Sawyer envs of `task` ("drawer-close" or
    "drawer-close-v3"), VecEnv-compatible and callable inside jit / lax.scan (not vmap).
    `horizon`: env steps per episode (default: the task's, as `make_vec`); `seed`: mixed into
    every reset's seeds; `obs_type`: "state" only; `frame_stack`: kept for the interface (state obs
    are not stacked, as in make_vec)."""
    if obs_type != "state":
        raise ValueError(f"the Meta-World Sawyer env gives state observations only "
                         f"(obs_type='state'), "
                         f"got obs_type={obs_type!r}; pixels need our MJX port (mjx_envs.make_vec)")
    name = canonical_metaworld_task(task)
    if not isinstance(num_envs, int) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive int, got {num_envs!r}")
    if action_repeat < 1:
        raise ValueError(f"action_repeat must be >= 1, got {action_repeat}")
    if frame_stack < 1:
        raise ValueError(f"frame_stack must be >= 1, got {frame_stack}")
    horizon = default_horizon(name) if horizon is None else int(horizon)
    if horizon < 1:
        raise ValueError(f"horizon must be >= 1, got {horizon}")
    return SawyerVecEnv(name, num_envs, action_repeat=action_repeat, horizon=horizon,
                      frame_stack=frame_stack, seed=seed)


__all__ = ["make_sawyer_vec", "SawyerVecEnv", "make_metaworld_env", "metaworld_tasks",
           "canonical_metaworld_task", "default_horizon"]
