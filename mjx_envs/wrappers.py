"""Wrappers over one env (all pure; batch them with jax.vmap).

Brax's wrappers assume brax's `State.pipeline_state`; ours carries `data`, keeps the terminal
observation for bootstrapping and treats diverged physics, so these are small own versions.

- `ActionRepeat(env, k)`: one agent step = k env steps, rewards summed, success = any; stops
  stepping once the episode ended inside the repeat.
- `EpisodeLimit(env, horizon)`: truncation after `horizon` env steps, kept apart from
  termination in `info["truncation"]` (Meta-World tasks never terminate themselves).
- `AutoReset(env)`: a finished episode (time limit or diverged physics) is replaced by a fresh
  reset; the last observation of the old episode stays in `info["final_obs"]`, its return and
  success in `info["episode_return"]`/`info["episode_success"]`, and resets caused by
  divergence are counted in `metrics["diverged"]`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from mjx_envs.base import State, where_state


class Wrapper:
    def __init__(self, env):
        self.env = env

    def __getattr__(self, name):
        if name == "env":  # not set yet (e.g. while unpickling): no endless recursion
            raise AttributeError(name)
        return getattr(self.env, name)

    def reset(self, key: jax.Array) -> State:
        return self.env.reset(key)

    def step(self, state: State, action: jax.Array) -> State:
        return self.env.step(state, action)


class EpisodeLimit(Wrapper):
    """Truncates after `horizon` env steps; `info["steps"]` counts env steps of the episode."""

    def __init__(self, env, horizon: int):
        super().__init__(env)
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        self.horizon = int(horizon)

    def reset(self, key):
        s = self.env.reset(key)
        return s.replace(info=s.info | {"steps": jnp.zeros((), jnp.int32),
                                        "truncation": jnp.zeros((), jnp.float32)})

    def step(self, state, action):
        s = self.env.step(state, action)
        steps = state.info["steps"] + 1
        truncation = (steps >= self.horizon) | (s.done > 0)  # divergence cuts short too
        return s.replace(done=jnp.maximum(s.done, (steps >= self.horizon).astype(jnp.float32)),
                         info=s.info | {"steps": steps,
                                        "truncation": truncation.astype(jnp.float32)})


class ActionRepeat(Wrapper):
    """Repeats each action `repeat` times; reward summed, metrics["success"] = any step's."""

    def __init__(self, env, repeat: int):
        super().__init__(env)
        if repeat < 1:
            raise ValueError(f"action_repeat must be >= 1, got {repeat}")
        self.repeat = int(repeat)

    def step(self, state, action):
        def body(carry, _):
            s, total, success, diverged = carry
            nxt = self.env.step(s, action)
            # freeze once the episode is over inside the repeat
            nxt = where_state(s.done > 0, s, nxt)
            stepped = s.done <= 0
            total = total + jnp.where(stepped, nxt.reward, 0.0)
            success = jnp.maximum(success, jnp.where(stepped, nxt.metrics["success"], 0.0))
            diverged = jnp.maximum(diverged, jnp.where(stepped, nxt.metrics["diverged"], 0.0))
            return (nxt, total, success, diverged), None

        zero = jnp.zeros((), jnp.float32)
        start = state.replace(done=jnp.zeros_like(state.done))
        (s, total, success, diverged), _ = jax.lax.scan(
            body, (start, zero, zero, zero), None, length=self.repeat)
        metrics = s.metrics | {"success": success, "diverged": diverged}
        return s.replace(reward=total, metrics=metrics)


class AutoReset(Wrapper):
    """Resets finished episodes in place (see module docstring): `reset` adds the bookkeeping
    keys, `merge` is the per-env step of an auto-reset, which `VecEnv.step` vmaps (computing
    the fresh resets only on steps where some env finished)."""

    def reset(self, key):
        key, sub = jax.random.split(key)
        s = self.env.reset(sub)
        zero = jnp.zeros((), jnp.float32)
        return s.replace(info=s.info | {"rng": key, "final_obs": s.obs, "episode_return": zero,
                                        "episode_success": zero, "running_return": zero,
                                        "running_success": s.metrics["success"]})

    @staticmethod
    def merge(state: State, stepped: State, fresh: State, key: jax.Array) -> State:
        """Where `stepped` is done, swap in `fresh`; keep episode bookkeeping. Pure, per env;
        `make_vec` vmaps it and only computes `fresh` on steps where some env finished."""
        done = stepped.done > 0
        pick = lambda new, old: jnp.where(done, new, old)  # noqa: E731
        info = {k: jax.tree.map(pick, fresh.info[k], v) for k, v in stepped.info.items()}
        info |= {"truncation": stepped.info.get("truncation", stepped.done), "rng": key,
                 "final_obs": stepped.obs}
        info |= episode_stats(state.info, stepped.reward, stepped.metrics["success"],
                              stepped.done, fresh.metrics["success"])
        return stepped.replace(data=stepped.data.where(done, fresh.data),
                               obs=pick(fresh.obs, stepped.obs), info=info)


def episode_stats(info: dict, reward, success, done, fresh_success) -> dict:
    """The episode keys of an auto-reset after one step (`info`: the keys before it): the
    running return and success, and the last finished episode's. `fresh_success`: the success
    flag of the state a finished env was reset to. Shared by `AutoReset.merge` and
    `mjx_envs.sawyer`'s envs."""
    done = done > 0
    running_return = info["running_return"] + reward
    running_success = jnp.maximum(info["running_success"], success)
    return {"episode_return": jnp.where(done, running_return, info["episode_return"]),
            "episode_success": jnp.where(done, running_success, info["episode_success"]),
            "running_return": jnp.where(done, 0.0, running_return),
            "running_success": jnp.where(done, fresh_success, running_success)}


AUTO_RESET_KEYS = ("rng", "final_obs", "episode_return", "episode_success", "running_return",
                   "running_success")


def _strip(state: State) -> State:
    """The inner env's view of an auto-reset state (without the bookkeeping keys)."""
    return state.replace(info={k: v for k, v in state.info.items() if k not in AUTO_RESET_KEYS})
