"""Training the `learned` success prior (its network and loading: `priors.learned`): a
task-conditioned classifier distilled from rollout data across
the tasks, standing in for the paper's proxy success model (Sec. 4.3: 50k offline samples
from replay over the 8 tasks, task-embedding conditioned; 1.7% false positives, 9.9% false
negatives on held-out data). It reads the 39-float state.

Data: rollouts of a clean and of noisy experts (so both outcomes are common), labelled by the
simulator's success flag; held-out rates come from rollouts with other seeds.

    python -m priors.learned_success --out success.msgpack      # also writes success.json
    priors.make_success("learned:success.msgpack")
"""

from __future__ import annotations

import argparse

import jax
import numpy as np
import optax

import mjx_envs
from priors.fitting import check_trainable, collect, fit
from priors.learned import SuccessNet, embedded_tasks, save_params

SOURCES = ("expert", "expert+uniform(0.5)", "expert+invert(0.5)")


def dataset(tasks, sources, episodes: int, seed: int):
    xs, ts, ys = [], [], []
    for task in tasks:
        for j, src in enumerate(sources):
            x, _, y = collect(task, src, episodes, seed * 101 + j)
            xs.append(x), ys.append(y), ts.append(np.full(len(x), mjx_envs.task_id(task)))
    return (np.concatenate(xs).astype(np.float32), np.concatenate(ts).astype(np.int32),
            np.concatenate(ys).astype(np.float32))


def fit_classifier(states, task_ids, labels, *, epochs: int = 30, seed: int = 0):
    """Binary cross-entropy on the logit."""
    return fit(SuccessNet(), lambda logit, y: optax.sigmoid_binary_cross_entropy(logit, y).mean(),
               (states, task_ids, labels), epochs=epochs, seed=seed)


def error_rates(params, states, task_ids, labels) -> dict:
    """False-positive rate P(pred 1 | fail) and false-negative rate P(pred 0 | success)."""
    pred = np.asarray(jax.jit(SuccessNet().apply)(params, states, task_ids) > 0.0)
    truth = labels > 0.5
    return {"false_positive": float(pred[~truth].mean()) if (~truth).any() else float("nan"),
            "false_negative": float((~pred[truth]).mean()) if truth.any() else float("nan"),
            "samples": int(len(labels)), "positives": int(truth.sum())}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description="Train the learned success prior.")
    p.add_argument("--tasks", nargs="+", default=list(embedded_tasks()))
    p.add_argument("--sources", nargs="+", default=list(SOURCES))
    p.add_argument("--episodes", type=int, default=32, help="rollouts per task and source")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    check_trainable(a.tasks)
    train_data = dataset(a.tasks, a.sources, a.episodes, a.seed)
    held_out = dataset(a.tasks, a.sources, max(1, a.episodes // 4), a.seed + 1000)
    params, loss = fit_classifier(*train_data, epochs=a.epochs, seed=a.seed)
    report = {"out": a.out, "tasks": a.tasks, "sources": a.sources, "final_bce": loss,
              "train": error_rates(params, *train_data),
              "held_out": error_rates(params, *held_out),
              "held_out_per_task": {t: error_rates(params, *(d[held_out[1] == mjx_envs.task_id(t)]
                                                             for d in held_out))
                                    for t in a.tasks}}
    save_params(a.out, params, report)


if __name__ == "__main__":
    main()
