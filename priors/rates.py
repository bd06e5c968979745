"""Success rates of a policy prior acting alone, with their sampling error: the one place a
rate (success at some step, averaged over resets) and its interval are computed.

    rate = success_rate("hammer", "weak", episodes=200, action_repeat=2)
    rate["rate"], rate["ci95"]                     # the mean and its Wilson 95% interval
"""

from __future__ import annotations

import math
import time

import jax
import jax.numpy as jnp
import numpy as np

# the paper's training setting, fac_jax.TrainConfig's default: a prior's rate is measured as
# training acts
from mjx_envs.names import ACTION_REPEAT
from priors.rollouts import prior_rollout


def wilson_interval(successes: float, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial rate (95% at z = 1.96): unlike the normal
    approximation it stays inside [0, 1] and is not empty at 0 or n successes."""
    if n < 1:
        raise ValueError(f"a rate needs at least one episode, got n={n}")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_of(won) -> np.ndarray | float:
    """The success rate of per-episode flags `won` [..., episodes] (1 where the episode
    succeeded at some step): their mean over the last axis."""
    out = np.mean(np.asarray(won, np.float64) > 0, axis=-1)
    return float(out) if out.ndim == 0 else out


def rate_record(won) -> dict:
    """{"rate", "ci95", "episodes"} of per-episode flags `won` [episodes]: the rate and its
    Wilson 95% interval."""
    won = np.asarray(won).reshape(-1)
    rate = rate_of(won)
    return {"rate": rate, "ci95": list(wilson_interval(round(rate * won.size), won.size)),
            "episodes": int(won.size)}


def batched_won(task: str, specs, episodes: int, seed: int, *, impl: str | None = None,
                action_repeat: int = ACTION_REPEAT):
    """(per-episode success flags [len(specs), episodes] of each policy spec in `specs` over
    the same `episodes` resets, the physics backend): one program, the specs' parameters
    batched (they must share one structure, e.g. one corruption family at several levels)."""
    from priors.specs import make_policy

    specs = list(specs)
    roll = prior_rollout(task, specs[0], episodes, impl=impl, runs=len(specs),
                         action_repeat=action_repeat)
    params = jax.tree.map(lambda *x: jnp.stack(x),
                          *[make_policy(s, task).params for s in specs])
    keys = jnp.stack([jax.random.key(seed)] * len(specs))  # the same resets for every spec
    return np.asarray(jax.device_get(jax.jit(roll)(keys, params))[0]), roll.impl


def batched_rates(task: str, specs, episodes: int, seed: int, *, impl: str | None = None,
                  action_repeat: int = ACTION_REPEAT):
    """(success rate of each policy spec in `specs`, the physics backend): `batched_won`'s
    flags as rates."""
    won, impl = batched_won(task, specs, episodes, seed, impl=impl, action_repeat=action_repeat)
    return [float(r) for r in rate_of(won)], impl


def success_rate(task: str, policy: str, episodes: int, *, seed: int = 0,
                 impl: str | None = None, action_repeat: int = ACTION_REPEAT) -> dict:
    """`policy` alone on `task` over `episodes` random resets, as training acts (its action
    repeat, the task's horizon): {"rate", "ci95", "episodes", "action_repeat", "impl",
    "wall_s"}."""
    t0 = time.perf_counter()
    won, impl = batched_won(task, [policy], episodes, seed, impl=impl,
                            action_repeat=action_repeat)
    return rate_record(won[0]) | {"action_repeat": action_repeat, "impl": impl,
                                  "wall_s": time.perf_counter() - t0}


__all__ = ["ACTION_REPEAT", "wilson_interval", "rate_of", "rate_record", "batched_won",
           "batched_rates", "success_rate"]
