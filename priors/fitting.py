"""Training helpers shared by the trained priors' scripts: rollout data of a prior, the
paper's supervised optimiser, and the check that tasks have an embedding slot."""

from __future__ import annotations

import flax.linen as nn
import jax
import jax.numpy as jnp
import optax

import mjx_envs

from priors.learned import embedded_tasks
from priors.rollouts import rollout
from priors.specs import make_policy


def check_trainable(tasks) -> None:
    """Training refuses tasks without an embedding slot (before any rollout)."""
    bad = [t for t in tasks if mjx_envs.canonical_task(t) not in embedded_tasks()]
    if bad:
        raise ValueError(f"{', '.join(bad)}: no slot in the learned priors' 8-way task "
                         "embedding (the paper's tasks); widen it to train on MT10")


def collect(task: str, source: str, episodes: int, seed: int):
    """(states [N, 39], actions [N, 4], env success [N]) from `episodes` rollouts of the
    `source` prior; the action labels are the noisy actions it took."""
    prior = make_policy(source, task)
    venv = mjx_envs.make_vec(task, episodes, action_repeat=1)

    def roll(key):  # reset and actions from the one key
        return rollout(venv, prior, (key, key), record=lambda s, a, s2: (
            s.obs, a, s.metrics["success"])).records

    obs, acts, won = jax.device_get(jax.jit(roll)(jax.random.key(seed)))
    return obs.reshape(-1, obs.shape[-1]), acts.reshape(-1, acts.shape[-1]), won.reshape(-1)


def fit(net: nn.Module, loss_fn, data: tuple, *, epochs: int, batch: int = 256,
        lr: float = 5e-4, seed: int = 0):
    """Supervised training with the paper's optimiser settings (AdamW 5e-4, weight decay 1e-4,
    cosine schedule, gradient norm 1). `data` = (states, task_ids, *targets);
    `loss_fn(outputs, *targets) -> scalar`. Returns (params, last batch loss)."""
    n = len(data[0])
    if n == 0:
        raise ValueError("fit: no training samples (more episodes or tasks?)")
    batch = min(batch, n)  # a tiny dataset trains in one full batch per epoch
    steps_per_epoch = n // batch
    total = epochs * steps_per_epoch
    opt = optax.chain(optax.clip_by_global_norm(1.0),
                      optax.adamw(optax.cosine_decay_schedule(lr, total), weight_decay=1e-4))
    params = net.init(jax.random.key(seed), data[0][:1], data[1][:1])
    state = opt.init(params)
    data = tuple(map(jnp.asarray, data))

    @jax.jit
    def epoch(carry, key):
        def step(c, idx):
            p, s = c
            x, t, *ys = (d[idx] for d in data)
            loss, g = jax.value_and_grad(lambda q: loss_fn(net.apply(q, x, t), *ys))(p)
            upd, s = opt.update(g, s, p)
            return (optax.apply_updates(p, upd), s), loss

        perm = jax.random.permutation(key, n)[: steps_per_epoch * batch]
        return jax.lax.scan(step, carry, perm.reshape(steps_per_epoch, batch))

    carry, losses = (params, state), None
    for e in range(epochs):
        carry, losses = epoch(carry, jax.random.key(seed * 7919 + e))
    return carry[0], float(losses[-1])
