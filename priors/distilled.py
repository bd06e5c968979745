"""`distilled` policy prior: a small task-conditioned network trained by behaviour cloning on
rollouts of a noisy prior, standing in for the paper's diffusion-distilled prior (App. C.2:
conditioned on an 8-way one-hot task embedding; AdamW, lr 5e-4, weight decay 1e-4, cosine
schedule, gradient norm 1, batch 256). It reads the 39-float state.

    python -m priors.distilled --tasks drawer-open drawer-close --out distilled.msgpack
    priors.make_policy("distilled:distilled.msgpack")
"""

from __future__ import annotations

import argparse
import json
import os

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import serialization

import mjx_envs

from priors.base import PolicyPrior
from priors.rollouts import rollout
from priors.specs import make_policy

HIDDEN = (256, 256)
DEFAULT_SOURCE = "expert+uniform(0.5)"


class DistilledNet(nn.Module):
    @nn.compact
    def __call__(self, state, task_id):
        onehot = jax.nn.one_hot(task_id, len(mjx_envs.PAPER_TASKS))
        x = jnp.concatenate([state, onehot], axis=-1)
        for h in HIDDEN:
            x = nn.relu(nn.Dense(h)(x))
        return jnp.tanh(nn.Dense(mjx_envs.ACTION_SIZE)(x))


def distilled_policy(params) -> PolicyPrior:
    net = DistilledNet()
    return PolicyPrior(params=params, name="distilled",
                       act_fn=lambda p, inp, c, k: (net.apply(p, inp.state, inp.task_id), c))


def load_params(path: str, net: nn.Module, what: str, module: str):
    """Weights of a (state, task_id) network saved by `python -m MODULE --out PATH`."""
    if not os.path.exists(path):
        raise ValueError(f"{what}: no weights at {path!r}; train them with "
                         f"`python -m {module} --out PATH`")
    template = net.init(jax.random.key(0), jnp.zeros((1, mjx_envs.OBS_SIZE)),
                        jnp.zeros((1,), jnp.int32))
    with open(path, "rb") as f:
        return serialization.from_bytes(template, f.read())


def embedded_tasks() -> tuple[str, ...]:
    """Tasks the learned priors' one-hot task embedding has a slot for: the paper's eight
    (the shipped weights' input width); covering MT10 means widening it and retraining."""
    return mjx_envs.PAPER_TASKS


def trained_tasks(path: str) -> tuple[str, ...]:
    """The tasks learned weights at `path` were trained on, from the training record beside
    them (`.json`); without a record, every embedded task."""
    record = os.path.splitext(path)[0] + ".json"
    if not os.path.exists(record):
        return embedded_tasks()
    with open(record) as f:
        return tuple(mjx_envs.canonical_task(t) for t in json.load(f)["tasks"])


def check_covers(path: str, task: str | None, what: str) -> None:
    """Refuses `task` for weights not trained on it, before anything is built (a task outside
    the embedding would get an all-zero one-hot and a meaningless output)."""
    if task is None:
        return
    name = mjx_envs.canonical_task(task)
    trained = trained_tasks(path)
    if name not in trained:
        raise ValueError(f"{what} {path} was not trained on {name!r} (trained on: "
                         f"{', '.join(trained)}); use a prior that covers it, e.g. `expert`, "
                         "or retrain (the task embedding covers the paper's 8 tasks only)")


def check_trainable(tasks) -> None:
    """Training refuses tasks without an embedding slot (before any rollout)."""
    bad = [t for t in tasks if mjx_envs.canonical_task(t) not in embedded_tasks()]
    if bad:
        raise ValueError(f"{', '.join(bad)}: no slot in the learned priors' 8-way task "
                         "embedding (the paper's tasks); widen it to train on MT10")


def save_params(out: str, params, report: dict) -> None:
    """Writes the weights to `out` and the training record (what it was trained on, its
    rates) to `out` with .json for .msgpack, and prints the record."""
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "wb") as f:
        f.write(serialization.to_bytes(params))
    with open(os.path.splitext(out)[0] + ".json", "w") as f:
        json.dump(report, f, indent=2)
    print(json.dumps(report))


def load(path: str, task: str | None = None) -> PolicyPrior:
    """The distilled prior at `path`; with `task`, refused unless trained on it."""
    check_covers(path, task, "distilled policy prior")
    return distilled_policy(load_params(path, DistilledNet(), "distilled prior",
                                        "priors.distilled"))


def collect(task: str, source: str, episodes: int, seed: int):
    """(states [N, 39], actions [N, 4], env success [N]) from `episodes` rollouts of the
    `source` prior; the action labels are the noisy actions it took."""
    prior = make_policy(source, task)
    venv = mjx_envs.make_vec(task, episodes, action_repeat=1)

    def run(key):  # reset and actions from the one key
        return rollout(venv, prior, (key, key), record=lambda s, a, s2: (
            s.obs, a, s.metrics["success"])).records

    obs, acts, won = jax.device_get(jax.jit(run)(jax.random.key(seed)))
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


def fit_policy(states, actions, task_ids, *, epochs: int = 300, batch: int = 256,
               lr: float = 5e-4, seed: int = 0):
    """Behaviour cloning (MSE on the mean action)."""
    return fit(DistilledNet(), lambda out, y: jnp.mean(jnp.square(out - y)),
               (states, task_ids, actions), epochs=epochs, batch=batch, lr=lr, seed=seed)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description="Train the distilled policy prior by BC.")
    p.add_argument("--tasks", nargs="+", default=list(embedded_tasks()))
    p.add_argument("--source", default=DEFAULT_SOURCE, help="prior whose rollouts are cloned")
    p.add_argument("--episodes", type=int, default=50, help="rollouts per task")
    p.add_argument("--epochs", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    check_trainable(a.tasks)
    xs, ys, ts = [], [], []
    for t in a.tasks:
        x, y, _ = collect(t, a.source, a.episodes, a.seed)
        xs.append(x), ys.append(y), ts.append(np.full(len(x), mjx_envs.task_id(t), np.int32))
    params, loss = fit_policy(np.concatenate(xs), np.concatenate(ys), np.concatenate(ts),
                         epochs=a.epochs, seed=a.seed)
    save_params(a.out, params, {"out": a.out, "tasks": a.tasks, "source": a.source,
                                "episodes": a.episodes, "epochs": a.epochs, "seed": a.seed,
                                "samples": int(sum(len(x) for x in xs)), "final_bc_loss": loss})


if __name__ == "__main__":
    main()
