"""Our tasks as Brax envs, for Brax's own trainers (`brax.training.agents.ppo/sac`).

    from mjx_envs.brax import brax_env
    env = brax_env("drawer-open", action_repeat=2)  # a brax.envs.Env (state observations)
    make_policy, params, _ = ppo.train(environment=env, num_timesteps=...,
                                       episode_length=env.episode_length)

`register_envs()` adds every task to Brax's registry under its name (`brax.envs.get_environment(
"drawer-open")`). The state is a `brax.envs.State` whose `pipeline_state` is the physics data
of the chosen backend (`impl`, as `mjx_envs.make`); `metrics` holds Meta-World's info terms with
fixed keys (`METRIC_KEYS`, success among them), which Brax's `EpisodeWrapper` sums over an
episode, plus `first_success`: 1 on the step an episode first succeeds, so its episode sum
(Brax's `eval/episode_first_success`) is the fraction of episodes that succeeded at any step,
Meta-World's success rate. Episodes never end on their own: Brax's training wrappers add the time limit
(`episode_length`, the task's horizon `env.horizon`) and action repeat. A diverged simulation
ends its episode (done=1, metrics["diverged"]=1), as in `mjx_envs.make`.

Action repeat: pass it here (`brax_env(task, action_repeat=2)`, reward summed, success of any
repeated step, as `mjx_envs.make_vec`) and give Brax `action_repeat=1` and
`episode_length=env.episode_length` (agent steps): Brax's own action repeat keeps only the last
repeated step's metrics, which can miss the step that first succeeded.

Brax's `AutoResetWrapper` resets an env to its own first state, so each env repeats one task
draw; PPO's `num_resets_per_eval` draws new ones.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
from brax.envs import base as brax_base

import mjx_envs
from mjx_envs.base import METRIC_KEYS, State
from mjx_envs.batched import episode_steps
from mjx_envs.wrappers import ActionRepeat


class BraxTaskEnv(brax_base.Env):
    """One env of a task (`mjx_envs.make(task, obs_type="state", **make_kwargs)`) as a Brax env."""

    def __init__(self, task: str, action_repeat: int = 1, **make_kwargs):
        if make_kwargs.get("obs_type", "state") != "state":
            raise ValueError("brax_env supports state observations only (Brax's trainers "
                             "take vectors); for pixels use mjx_envs.make_vec")
        make_kwargs.pop("obs_type", None)
        env = mjx_envs.make(task, obs_type="state", **make_kwargs)
        self._env = ActionRepeat(env, action_repeat)
        self.action_repeat = self._env.repeat
        self.task = mjx_envs.canonical_task(task)

    def reset(self, rng: jax.Array) -> brax_base.State:
        s = self._env.reset(rng)
        zero = jnp.zeros((), jnp.float32)
        return _to_brax(s.replace(metrics=s.metrics | {"first_success": zero},
                                  info=s.info | {"ever_success": zero}))

    def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
        ours = State(data=state.pipeline_state, obs=state.obs, reward=state.reward,
                     done=state.done, metrics={k: state.metrics[k] for k in METRIC_KEYS},
                     info=state.info)
        s = self._env.step(ours, action)
        # Brax's AutoResetWrapper restores the first state but not info; its step counter at 0
        # marks an episode's first step
        before = jnp.where(state.info.get("steps", 1) == 0, 0.0, state.info["ever_success"])
        success = s.metrics["success"]
        first = success * (1.0 - before)
        # keep metric keys Brax's wrappers added (EvalWrapper's "reward")
        return _to_brax(s.replace(
            metrics=state.metrics | s.metrics | {"first_success": first},
            info=s.info | {"ever_success": jnp.maximum(before, success)}))

    @property
    def observation_size(self) -> int:
        return self._env.observation_size

    @property
    def action_size(self) -> int:
        return self._env.action_size

    @property
    def backend(self) -> str:
        return self._env.impl

    @property
    def horizon(self) -> int:
        """Env steps per episode in Meta-World."""
        return self._env.horizon

    @property
    def episode_length(self) -> int:
        """Steps of this env (each `action_repeat` env steps) per episode: Brax's
        `episode_length`."""
        return episode_steps(self.horizon, self.action_repeat)


def _to_brax(s: State) -> brax_base.State:
    # info passes through whole: Brax's wrappers keep their own keys in it
    return brax_base.State(pipeline_state=s.data, obs=s.obs, reward=s.reward, done=s.done,
                           metrics=dict(s.metrics), info=s.info)


def brax_env(task: str, action_repeat: int = 1, **make_kwargs) -> BraxTaskEnv:
    """A `brax.envs.Env` of `task`, each step `action_repeat` env steps; `make_kwargs` as
    `mjx_envs.make` (impl, solver_iterations, ls_iterations, max_worlds). With impl="warp",
    pass max_worlds >= the envs Brax will vmap."""
    return BraxTaskEnv(task, action_repeat, **make_kwargs)


def register_envs() -> None:
    """Registers every task with `brax.envs.register_environment` under its name (again is
    harmless)."""
    from brax import envs

    for task in mjx_envs.TASKS:
        envs.register_environment(task, functools.partial(BraxTaskEnv, task))
