"""The trained priors as they are used: their networks, the priors built on them, and their
weights' I/O (load by path or by the shipped name, `priors.specs`). Training them lives in
`priors.distilled`, `priors.learned_success` and `priors.vip` (each also a script), with the
shared training helpers in `priors.fitting`.

- distilled policy: a (state, task one-hot) MLP cloned from a noisy prior's rollouts;
- learned success: a (state, task one-hot) classifier of the simulator's success flag;
- vip value: V(o, g) = -||phi(o) - phi(g)|| with phi from VIP's objective.
"""

from __future__ import annotations

import json
import os

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
from flax import serialization

import mjx_envs

from priors.base import PolicyPrior, SuccessPrior, ValuePrior

POLICY_HIDDEN = (256, 256)
SUCCESS_HIDDEN = (256, 256)
EMBED = 32  # vip's embedding size


class DistilledNet(nn.Module):
    @nn.compact
    def __call__(self, state, task_id):
        onehot = jax.nn.one_hot(task_id, len(mjx_envs.PAPER_TASKS))
        x = jnp.concatenate([state, onehot], axis=-1)
        for h in POLICY_HIDDEN:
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


def save_params(out: str, params, report: dict) -> None:
    """Writes the weights to `out` and the training record (what it was trained on, its
    rates) to `out` with .json for .msgpack, and prints the record."""
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "wb") as f:
        f.write(serialization.to_bytes(params))
    with open(os.path.splitext(out)[0] + ".json", "w") as f:
        json.dump(report, f, indent=2)
    print(json.dumps(report))


def load_distilled(path: str, task: str | None = None) -> PolicyPrior:
    """The distilled prior at `path`; with `task`, refused unless trained on it."""
    check_covers(path, task, "distilled policy prior")
    return distilled_policy(load_params(path, DistilledNet(), "distilled prior",
                                        "priors.distilled"))


class SuccessNet(nn.Module):
    @nn.compact
    def __call__(self, state, task_id):
        x = jnp.concatenate([state, jax.nn.one_hot(task_id, len(mjx_envs.PAPER_TASKS))], -1)
        for h in SUCCESS_HIDDEN:
            x = nn.relu(nn.Dense(h)(x))
        return nn.Dense(1)(x)[..., 0]  # logit


def learned_success(params) -> SuccessPrior:
    net = SuccessNet()
    return SuccessPrior(params=params, name="learned", reads="state",
                        success_fn=lambda p, inp, key: (net.apply(p, inp.state, inp.task_id)
                                                        > 0.0).astype(jnp.float32))


def load_learned_success(path: str, task: str | None = None) -> SuccessPrior:
    """The classifier at `path`; with `task`, refused unless trained on it."""
    check_covers(path, task, "learned success prior")
    return learned_success(load_params(path, SuccessNet(), "learned success prior",
                                       "priors.learned_success"))


def blocks(x, k: int):
    """[..., H, W, C] -> [..., H/k, W/k, k*k*C]: each k x k block of pixels as one vector."""
    *lead, h, w, c = x.shape
    x = x.reshape(*lead, h // k, k, w // k, k, c)
    return jnp.swapaxes(x, -4, -3).reshape(*lead, h // k, w // k, k * k * c)


class Phi(nn.Module):
    """VIP's embedding phi. On pixels (the newest 84x84 frame): three patch layers, each a
    Dense on non-overlapping k x k blocks (k = 7, 2, 2: 12x12, 6x6, 3x3 cells of 64), i.e.
    convolutions whose stride is their size, written as matrix products so that their gradients
    run fast inside XLA's CPU loops (where a strided convolution's gradient falls back to a
    slow kernel); then an MLP, as on the 39-float state."""
    pixels: bool = False

    @nn.compact
    def __call__(self, o):
        if self.pixels:
            x = o[..., -3:].astype(jnp.float32) / 255.0 - 0.5  # newest frame
            for k in (7, 2, 2):
                x = nn.relu(nn.Dense(64)(blocks(x, k)))
            x = x.reshape(x.shape[:-3] + (-1,))
        else:
            x = o
        x = nn.relu(nn.Dense(256)(x))
        return nn.Dense(EMBED)(x)


def phi_distance(a, b):
    """||a - b||, with a finite gradient where a == b (the goal itself)."""
    return jnp.sqrt(jnp.sum(jnp.square(a - b), axis=-1) + 1e-8)


def vip_value(params, goals, pixels: bool) -> ValuePrior:
    """goals: [len(TASK_IDS), EMBED] per-task goal embeddings (8 rows in older files; rows of
    tasks without data unused)."""
    net = Phi(pixels)

    def value_fn(p, inp):
        o = inp.pixels if pixels else inp.state
        if o is None:
            raise ValueError("this vip prior reads pixels; the PriorInput has none")
        g = p["goals"][inp.task_id]
        return -phi_distance(net.apply(p["phi"], o), g)

    return ValuePrior(params={"phi": params, "goals": goals}, value_fn=value_fn, name="vip",
                      reads="pixels" if pixels else "state")


def load_vip(path: str, task: str | None = None) -> ValuePrior:
    """The VIP value prior at `path`; with `task`, refused unless it was trained on it (other
    tasks' goal rows are zeros: a meaningless potential)."""
    if not os.path.exists(path):
        raise ValueError(f"vip prior: no weights at {path!r}; train them with "
                         "`python -m priors.vip --out PATH`")
    with open(path, "rb") as f:
        blob = serialization.msgpack_restore(f.read())
    if task is not None:
        rows = mjx_envs.TASK_IDS[:len(blob["goals"])]  # files before MT10 have the paper's 8
        trained = [t for i, t in enumerate(rows) if np.any(blob["goals"][i])]
        if mjx_envs.TASK_IDS[mjx_envs.task_id(task)] not in trained:
            raise ValueError(f"vip prior {path} has no goal for {task} (trained on "
                             f"{', '.join(trained)}); train one with `python -m priors.vip "
                             f"--tasks {task} ...`")
    pixels = bool(blob["pixels"])
    example = jnp.zeros((1, 84, 84, 3), jnp.uint8) if pixels else jnp.zeros((1, mjx_envs.OBS_SIZE))
    template = Phi(pixels).init(jax.random.key(0), example)
    phi = serialization.from_state_dict(template, blob["phi"])
    return vip_value(phi, jnp.asarray(blob["goals"]), pixels)
