"""The paper's policy-prior corruptions (Sec. 4.3), composable over any policy prior.

- `discretize`: each action dimension to {-1, 0, +1} by its sign (deterministic; 0 stays 0).
  Sign, not rounding: rounding zeroes every |a| < 0.5, which stalls a P-controlled expert
  0.5/gain short of its target (measured: expert+round 0.00 on drawer-open, 50 resets); the
  paper finds discretized priors about as good as clean ones.
  `discretize(p)`: per step, with probability p (`discretize(1)` computes what `discretize`
  does; the rate is a param, so a sweep batches discretized and clean priors in one program).
- `uniform(p)`: per step, with probability p the whole 4-d action is replaced by U[-1, 1]^4.
- `invert(p)`:  per step, with probability p the whole action's sign is flipped (-1 -> +1).
p applies per step (one draw per env per step, all dimensions together): that is how a noisy
foundation model errs, a whole wrong command, not one wrong coordinate.
"""

from __future__ import annotations

import re

import jax
import jax.numpy as jnp

from priors.base import PolicyPrior


def discretize_action(a: jax.Array) -> jax.Array:
    return jnp.sign(a)


def discretize_some(a: jax.Array, p: float, key: jax.Array) -> jax.Array:
    hit = jax.random.bernoulli(key, p, a.shape[:-1])[..., None]
    return jnp.where(hit, discretize_action(a), a)


def uniform_action(a: jax.Array, p: float, key: jax.Array) -> jax.Array:
    k_flip, k_rand = jax.random.split(key)
    replace = jax.random.bernoulli(k_flip, p, a.shape[:-1])[..., None]
    return jnp.where(replace, jax.random.uniform(k_rand, a.shape, minval=-1.0, maxval=1.0), a)


def invert_action(a: jax.Array, p: float, key: jax.Array) -> jax.Array:
    flip = jax.random.bernoulli(key, p, a.shape[:-1])[..., None]
    return jnp.where(flip, -a, a)


def _wrap(prior: PolicyPrior, name: str, fn, p: float | None = None) -> PolicyPrior:
    """`fn(action, p, key)`; p is a parameter leaf (an array), so runs that differ only in p
    share one compiled program and a sweep vmaps over it."""
    inner_act, inner_carry = prior.act_fn, prior.init_carry_fn

    def act_fn(params, inp, carry, key):
        k_inner, k_noise = jax.random.split(key)
        a, carry = inner_act(params["inner"], inp, carry, k_inner)
        return fn(jnp.clip(a, -1.0, 1.0), params.get("p"), k_noise), carry

    def init_carry_fn(params, inp):
        return inner_carry(params["inner"], inp)

    params = {"inner": prior.params} | ({} if p is None else {"p": jnp.float32(p)})
    return prior.replace(params=params, act_fn=act_fn, init_carry_fn=init_carry_fn,
                         name=f"{prior.name}+{name}")


def _prob(p, what: str) -> float:
    p = float(p)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"{what}(p) needs 0 <= p <= 1, got {p}")
    return p


def discretize(prior: PolicyPrior, p: float | None = None) -> PolicyPrior:
    """Every action discretized, or with `p` each step's with probability p."""
    if p is None:
        return _wrap(prior, "discretize", lambda a, p, k: discretize_action(a))
    p = _prob(p, "discretize")
    return _wrap(prior, f"discretize({p:g})", discretize_some, p)


def uniform(prior: PolicyPrior, p: float) -> PolicyPrior:
    p = _prob(p, "uniform")
    return _wrap(prior, f"uniform({p:g})", uniform_action, p)


def invert(prior: PolicyPrior, p: float) -> PolicyPrior:
    p = _prob(p, "invert")
    return _wrap(prior, f"invert({p:g})", invert_action, p)


CORRUPTIONS = {"discretize": discretize, "uniform": uniform, "invert": invert}
_TERM = re.compile(r"^(\w+)(?:\(([^)]*)\))?$")


def apply_corruptions(prior: PolicyPrior, terms: list[str]) -> PolicyPrior:
    """terms like ["discretize", "uniform(0.2)"], applied left to right."""
    for term in terms:
        m = _TERM.match(term.strip())
        if not m or m.group(1) not in CORRUPTIONS:
            raise ValueError(f"unknown corruption {term!r}; known: discretize, discretize(p), "
                             "uniform(p), invert(p)")
        name, arg = m.group(1), m.group(2)
        if name == "discretize":
            prior = discretize(prior, arg if arg else None)
        else:
            if not arg:
                raise ValueError(f"{name} needs a probability, e.g. {name}(0.2)")
            prior = CORRUPTIONS[name](prior, arg)
    return prior
