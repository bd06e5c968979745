"""The prior interface: a prior is a `flax.struct.dataclass` holding its parameters (a pytree,
possibly empty) and pure functions kept as static fields, so a prior passes through `jit`,
`vmap` and `lax.scan` like any pytree, and swapping priors never touches the agent.

Every function takes a `PriorInput` (batched or not: all leading axes are batch axes) and, where
it is random, an explicit PRNG key:

- policy prior:  `act(prior, inp, carry, key) -> (action, carry)`; the action is the mean of the
  Gaussian prior N(M_pi(s), sigma^2). `carry` is the prior's memory (a pytree; `()` for
  stateless priors), made by `init_carry(prior, inp)` at each episode start. One interface
  serves stateless priors (expert, distilled) and stateful ones (plan) alike.
- value prior:   `value(prior, inp) -> [...]` float, the potential M_V(s) of Sec. 3.2.
- success prior: `success(prior, inp, key) -> [...]` in {0., 1.}, the success reward M_R(s).

Which part of the input a prior reads is its `reads` field ("state", "pixels" or
"env_success").
"""

from __future__ import annotations

from typing import Any, Callable

import jax
import jax.numpy as jnp
from flax import struct

import mjx_envs

PRIOR_KINDS = ("policy", "value", "success")  # the three priors of RLFP


@struct.dataclass
class PriorInput:
    """What the env gives a prior. `state`: the 39 Meta-World floats (for pixel envs, the state
    the env keeps in `info["state_obs"]`); `task_id`: int index into `mjx_envs.TASK_IDS`
    (the paper's 8-way task embedding); `env_success`: the simulator's 0/1 success flag (read
    only by the ground-truth success prior); `pixels`: uint8 [..., 84, 84, 3k] or None."""

    state: jax.Array
    task_id: jax.Array
    env_success: jax.Array
    pixels: jax.Array | None = None

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.state.shape[:-1]


def prior_input(state, task: str | int | jax.Array, env_success=None, pixels=None) -> PriorInput:
    """Builds a PriorInput; `task` may be a task name or id (broadcast over the batch)."""
    state = jnp.asarray(state, jnp.float32)
    if state.shape[-1:] != (mjx_envs.OBS_SIZE,):
        raise ValueError(f"state must end in {mjx_envs.OBS_SIZE} floats, got {state.shape}")
    tid = mjx_envs.task_id(task) if isinstance(task, str) else task
    tid = jnp.broadcast_to(jnp.asarray(tid, jnp.int32), state.shape[:-1])
    if env_success is None:
        env_success = jnp.zeros(state.shape[:-1], jnp.float32)
    return PriorInput(state=state, task_id=tid, env_success=jnp.asarray(env_success, jnp.float32),
                      pixels=pixels)


def _no_carry(params, inp):
    return ()


@struct.dataclass
class PolicyPrior:
    """`act_fn(params, inp, carry, key) -> (action [..., 4] in [-1, 1], carry)`;
    `init_carry_fn(params, inp) -> carry`."""

    params: Any
    act_fn: Callable = struct.field(pytree_node=False)
    init_carry_fn: Callable = struct.field(pytree_node=False, default=_no_carry)
    name: str = struct.field(pytree_node=False, default="policy")
    reads: str = struct.field(pytree_node=False, default="state")
    # False for `none`: FAC then drops the KL-to-prior term (and prior warm-up / Q-filter).
    active: bool = struct.field(pytree_node=False, default=True)


@struct.dataclass
class ValuePrior:
    """`value_fn(params, inp) -> [...]` float potential."""

    params: Any
    value_fn: Callable = struct.field(pytree_node=False)
    name: str = struct.field(pytree_node=False, default="value")
    reads: str = struct.field(pytree_node=False, default="state")
    active: bool = struct.field(pytree_node=False, default=True)


@struct.dataclass
class SuccessPrior:
    """`success_fn(params, inp, key) -> [...]` in {0., 1.}."""

    params: Any
    success_fn: Callable = struct.field(pytree_node=False)
    name: str = struct.field(pytree_node=False, default="success")
    reads: str = struct.field(pytree_node=False, default="env_success")
    active: bool = struct.field(pytree_node=False, default=True)


def act(prior: PolicyPrior, inp: PriorInput, carry, key: jax.Array):
    """M_pi(s, T): the prior's mean action and its next carry."""
    action, carry = prior.act_fn(prior.params, inp, carry, key)
    return jnp.clip(action, -1.0, 1.0).astype(jnp.float32), carry


def init_carry(prior: PolicyPrior, inp: PriorInput):
    return prior.init_carry_fn(prior.params, inp)


def value(prior: ValuePrior, inp: PriorInput) -> jax.Array:
    """M_V(s, T): the potential used in `shaped_reward`."""
    return prior.value_fn(prior.params, inp).astype(jnp.float32)


def success(prior: SuccessPrior, inp: PriorInput, key: jax.Array) -> jax.Array:
    """M_R(s, T) in {0., 1.}."""
    return prior.success_fn(prior.params, inp, key).astype(jnp.float32)


def reset_carry(prior: PolicyPrior, carry, inp: PriorInput, done: jax.Array):
    """Carry for the next step of a batch: fresh where an episode just ended (`done` [B])."""
    fresh = init_carry(prior, inp)

    def pick(new, old):
        d = jnp.reshape(done > 0, done.shape + (1,) * (old.ndim - done.ndim))
        return jnp.where(d, new, old)

    return jax.tree.map(pick, fresh, carry)
