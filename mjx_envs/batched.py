"""`BatchedEnv`: what fac_jax and priors need of a batch of envs. `mjx_envs.VecEnv` and
`mjx_envs.sawyer.SawyerVecEnv` satisfy it (`isinstance(venv, BatchedEnv)`)."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import jax

from mjx_envs.base import State
from mjx_envs.names import ACTION_SIZE


def episode_steps(horizon: int, action_repeat: int) -> int:
    """Agent steps per episode of `horizon` env steps: ceil(horizon / action_repeat)."""
    return -(-int(horizon) // int(action_repeat))


@runtime_checkable
class BatchedEnv(Protocol):
    """`num_envs` envs stepped together, auto-reset. `horizon` counts env steps, each agent step
    is `action_repeat` of them; states and actions are batched over `num_envs`."""

    num_envs: int
    obs_type: str  # "state" or "pixels"
    action_repeat: int
    horizon: int

    @property
    def episode_steps(self) -> int:
        """Agent steps per episode: ceil(horizon / action_repeat)."""

    @property
    def observation_shape(self) -> tuple[int, ...]: ...

    @property
    def action_size(self) -> int: ...

    @property
    def task_id(self) -> int:
        """`mjx_envs.task_id` of the env's task."""

    def reset(self, key: jax.Array) -> State: ...

    def step(self, state: State, action: jax.Array) -> State: ...

    def state_obs(self, state: State) -> jax.Array:
        """The 39-float state observation [num_envs, 39] (pixel envs too)."""

    def final_state_obs(self, state: State) -> jax.Array:
        """The last state observation of episodes that finished on this step."""


__all__ = ["BatchedEnv", "episode_steps"]


class EpisodeSizes:
    """`action_size` and `episode_steps` of a batched env with `horizon` and `action_repeat`
    (shared by `VecEnv` and `mjx_envs.sawyer.SawyerVecEnv`)."""

    @property
    def action_size(self) -> int:
        return ACTION_SIZE

    @property
    def episode_steps(self) -> int:
        """Agent steps per episode: ceil(horizon / action_repeat)."""
        return episode_steps(self.horizon, self.action_repeat)
