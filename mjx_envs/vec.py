"""`make_vec`: the paper's training setting as one batched env.

`VecEnv.reset(key)` returns a State batched over `num_envs`; `VecEnv.step(state, actions)` takes
actions of shape [num_envs, 4]. Inside: each env is ActionRepeat(EpisodeLimit(task)), vmapped;
finished envs are reset in place (`AutoReset.merge`), with the reset computed only on steps where
some env finished; pixels are rendered for the whole batch by one Warp render context sized for
`num_envs` (under a vmap over R copies, all R x num_envs worlds in one render), and stacked over
`frame_stack` frames (uint8 [num_envs, 84, 84, 3 * frame_stack]).
With pixels, the 39-float state stays in `info["state_obs"]` (priors and success detectors read
it) and `info["final_obs"]` holds the true last frame stack of a finished episode
(`info["final_state_obs"]` its state).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from mjx_envs.base import ACTION_SIZE, State
from mjx_envs.names import task_id
from mjx_envs.batched import EpisodeSizes
from mjx_envs.pixels import Renderer
from mjx_envs.wrappers import AUTO_RESET_KEYS, ActionRepeat, AutoReset, EpisodeLimit, _strip


@jax.custom_batching.custom_vmap
def any_over_copies(flag: jax.Array) -> jax.Array:
    """`flag` (a bool scalar) unchanged; under a vmap, whether it holds in any copy, unbatched
    (each enclosing vmap in turn), so a `lax.cond` on it stays a cond: a batched condition
    would turn it into a select that computes both branches on every step."""
    return flag


@any_over_copies.def_vmap
def _any_over_copies_vmap(axis_size, in_batched, flag):
    del axis_size
    return (any_over_copies(jnp.any(flag)) if in_batched[0] else flag), False


def check_step_inputs(num_envs: int, state: State, action, what: str) -> jax.Array:
    """Actions [num_envs, 4] for a state batched over num_envs, else a clear error."""
    action = jnp.asarray(action)
    if action.shape != (num_envs, ACTION_SIZE):
        raise ValueError(f"actions must have shape ({num_envs}, {ACTION_SIZE}), "
                         f"got {action.shape}")
    if state.done.shape != (num_envs,):
        raise ValueError(f"state is batched over {state.done.shape}, this {what} over "
                         f"({num_envs},)")
    return action


class VecEnv(EpisodeSizes):
    """The batched env of `make_vec` (module docstring); a `mjx_envs.BatchedEnv`."""

    def __init__(self, env, num_envs: int, *, obs_type: str, action_repeat: int, frame_stack: int,
                 horizon: int, lazy_reset: bool = True):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if frame_stack < 1:
            raise ValueError(f"frame_stack must be >= 1, got {frame_stack}")
        self.task_env = env
        self.num_envs = int(num_envs)
        self.obs_type = obs_type
        self.action_repeat = int(action_repeat)
        self.frame_stack = int(frame_stack)
        self.horizon = int(horizon)
        # lazy: resets computed (lax.cond) only on steps where an env finished; under a vmap
        # (runs, seeds) on steps where an env of any copy did (`any_over_copies`), so the cond
        # stays a cond (a select would reset and render every step, and carry constants
        # Warp's batching rejects). lazy_reset=False resets every step.
        self.lazy_reset = bool(lazy_reset)
        self._inner = ActionRepeat(EpisodeLimit(env, horizon), action_repeat)
        self._auto = AutoReset(self._inner)
        self.renderer = (Renderer(env, num_envs) if obs_type == "pixels"
                         else None)

    @property
    def observation_shape(self) -> tuple[int, ...]:
        if self.renderer is None:
            return (self.task_env.observation_size,)
        return (self.renderer.size, self.renderer.size, 3 * self.frame_stack)

    @property
    def task_id(self) -> int:
        """`mjx_envs.task_id` of the task."""
        return task_id(self.task_env.spec.name)

    def state_obs(self, state: State) -> jax.Array:
        """The 39-float state observation: `info["state_obs"]` with pixels, else `obs`."""
        return state.info["state_obs"] if self.renderer is not None else state.obs

    def final_state_obs(self, state: State) -> jax.Array:
        """A finished episode's last state observation: `info["final_state_obs"]` with pixels,
        else `info["final_obs"]`."""
        return state.info["final_state_obs" if self.renderer is not None else "final_obs"]

    def reset(self, key: jax.Array) -> State:
        s = jax.vmap(self._auto.reset)(
            jax.random.split(key, self.num_envs))
        if self.renderer is None:
            return s
        stack = jnp.tile(self.renderer.render_batch(s.data), (1, 1, 1, self.frame_stack))
        return s.replace(obs=stack, info=s.info | {"state_obs": s.obs, "final_state_obs": s.obs,
                                                   "final_obs": stack})

    def step(self, state: State, action: jax.Array) -> State:
        return self.step_with_final_data(state, action)[0]

    def step_with_final_data(self, state: State, action: jax.Array) -> tuple[State, Any]:
        """`step`, and each env's physics data before auto-resets (a finished episode's last
        state, which `mjx_envs.gym` renders as its final frame). Under jit an unused second
        output costs nothing."""
        action = check_step_inputs(self.num_envs, state, action, "VecEnv")
        pixels = self.renderer is not None
        inner = state.replace(obs=state.info["state_obs"]) if pixels else state
        inner = inner.replace(info={k: v for k, v in inner.info.items()
                                    if k not in ("state_obs", "final_state_obs")})
        # Default vmap axes also serve Warp: MJX's custom_vmap rules keep the fields Warp shares
        # across worlds (contacts, constraint rows) unbatched, and Data.where merges around them.
        stepped = jax.vmap(self._inner.step)(_strip(inner), action)
        keys = jax.vmap(jax.random.split)(inner.info["rng"])
        any_done = any_over_copies(jnp.any(stepped.done > 0))
        reset = lambda: jax.vmap(self._inner.reset)(keys[:, 1])  # noqa: E731
        fresh = jax.lax.cond(any_done, reset, lambda: stepped) if self.lazy_reset else reset()
        merged = jax.vmap(AutoReset.merge)(
            inner, stepped, fresh, keys[:, 0])
        if not pixels:
            return merged, stepped.data
        done = (stepped.done > 0)[:, None, None, None]
        size = 3
        # the true last frame of finished episodes: rendered only on steps where one finished
        render_last = lambda: self.renderer.render_batch(stepped.data)  # noqa: E731
        last = (jax.lax.cond(any_done, render_last, lambda: state.obs[..., -size:])
                if self.lazy_reset else render_last())
        final_stack = jnp.concatenate([state.obs[..., size:], last], axis=-1)
        frame = self.renderer.render_batch(merged.data)
        rolled = jnp.concatenate([state.obs[..., size:], frame], axis=-1)
        stack = jnp.where(done, jnp.tile(frame, (1, 1, 1, self.frame_stack)), rolled)
        info = merged.info | {"state_obs": merged.obs, "final_state_obs": merged.info["final_obs"],
                              "final_obs": jnp.where(done, final_stack, stack)}
        return merged.replace(obs=stack, info=info), stepped.data


__all__ = ["VecEnv", "AUTO_RESET_KEYS"]
