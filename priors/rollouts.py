"""A policy prior acting alone in a batched env (`mjx_envs.BatchedEnv`) from a reset.

    r = priors.rollout(venv, prior, key)                     # one episode per env
    r.won, r.ret                                             # success at any step, return
    r = priors.rollout(venv, prior, key, record=lambda s, a, s2: (s.obs, a))
    obs, actions = r.records                                 # [steps, num_envs, ...]
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple

import jax
import jax.numpy as jnp

import mjx_envs

from mjx_envs.base import State
from priors.base import PolicyPrior, act, init_carry, prior_input
from priors.specs import make_policy


class Rollout(NamedTuple):
    won: jax.Array   # [num_envs] 1 where the episode succeeded at any step
    ret: jax.Array   # [num_envs] reward summed over the steps
    first: State     # the reset state
    last: State      # the state after the last step
    records: Any     # record's outputs stacked over steps ([steps, ...]); None without record


def rollout(venv, prior: PolicyPrior, key, *, steps: int | None = None,
            record: Callable[[State, jax.Array, State], Any] | None = None) -> Rollout:
    """`prior` alone in `venv` for `steps` agent steps (default `venv.episode_steps`) from
    `venv.reset`, reading `venv.state_obs` and `venv.task_id`. `key`: one key, split as
    `reset_key, run_key = jax.random.split(key)`, or that pair given (e.g. `(key, key)`);
    step t acts with `jax.random.split(run_key, steps)[t]`. `record(s, a, s_next)` runs every
    step (`s` before the step, `a` the action, `s_next` after); its outputs come back stacked
    in `Rollout.records`."""
    reset_key, run_key = key if isinstance(key, (tuple, list)) else jax.random.split(key)
    steps = venv.episode_steps if steps is None else int(steps)
    tid = venv.task_id

    def inp(s):
        return prior_input(venv.state_obs(s), tid)

    def body(c, k):
        s, carry, won, ret = c
        a, carry = act(prior, inp(s), carry, k)
        s2 = venv.step(s, a)
        out = None if record is None else record(s, a, s2)
        return (s2, carry, jnp.maximum(won, s2.metrics["success"]), ret + s2.reward), out

    s0 = venv.reset(reset_key)
    zeros = jnp.zeros(venv.num_envs)
    init = (s0, init_carry(prior, inp(s0)), zeros, zeros)
    (last, _, won, ret), records = jax.lax.scan(body, init, jax.random.split(run_key, steps))
    return Rollout(won=won, ret=ret, first=s0, last=last, records=records)


def prior_rollout(task: str, policy: str, episodes: int, *, impl: str | None = None,
                  runs: int | None = None, action_repeat: int = 1, record=None, **overrides):
    """-> roll(key, params=None) -> (success at any step [episodes], return [episodes],
    final obj_to_target [episodes]): `rollout` of policy prior `policy` in a new
    `mjx_envs.make_vec(task, episodes)` (state obs) for the task's horizon; `params` replaces
    the prior's (same structure: another rate). `runs=R`: batched over R runs, as
    `fac_jax.make_train`'s functions are (`roll(keys[R], params[R])`, each output gains a
    leading runs axis; all runs' envs one batch of worlds). `record(state) -> pytree`, if
    given, is applied after every step and its values come back stacked over steps, as a 4th
    item. `overrides` go to `mjx_envs.make_vec` (e.g. solver_iterations, horizon).
    `roll.name`, `roll.impl`: the prior's name, the physics backend."""
    if runs is not None and runs < 1:
        raise ValueError(f"runs must be >= 1 (or None: one unbatched run), got {runs}")
    prior = make_policy(policy, task)
    venv = mjx_envs.make_vec(task, episodes, action_repeat=action_repeat, impl=impl,
                             max_worlds=episodes * (runs or 1), **overrides)
    after = None if record is None else (lambda s, a, s2: record(s2))

    def one(key, params=None):
        pol = prior if params is None else prior.replace(params=params)
        r = rollout(venv, pol, key, record=after)
        out = (r.won, r.ret, r.last.metrics["obj_to_target"])
        return out if record is None else out + (r.records,)

    roll = one if runs is None else jax.vmap(one)
    roll.name, roll.impl = prior.name, venv.task_env.impl
    return roll


__all__ = ["Rollout", "rollout", "prior_rollout"]
