"""Training the `learned` success prior (its network and loading: `priors.learned`): a
task-conditioned classifier distilled from rollout data across
the tasks, standing in for the paper's proxy success model (Sec. 4.3: 50k offline samples
from replay over the 8 tasks, task-embedding conditioned; 1.7% false positives, 9.9% false
negatives on held-out data). It reads the 39-float state.

Data, either of:
- rollouts of a clean and of noisy experts (so both outcomes are common), labelled by the
  simulator's success flag; held-out rates come from rollouts with other seeds (the shipped
  `learned`);
- `--data FILE...`: an agent's replay, the paper's way (`python -m experiments.success_replay`
  writes one file per task: next states and the env's success flag), the training rows
  subsampled to `--samples` (50k, the paper's) over all files, each file's last
  `--held-out-envs` envs held out; the record also gives the rates on the scripted rollouts'
  held-out set (the shipped `learned-replay`).

    python -m priors.learned_success --out success.msgpack      # also writes success.json
    priors.make_success("learned:success.msgpack")
"""

from __future__ import annotations

import argparse
import os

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


def replay_dataset(paths, samples: int, held_out_envs: int, seed: int):
    """The replay files' rows -> (train, held_out), each (states, task ids, labels): a file's
    envs numbered >= its env count - `held_out_envs` held out, the rest subsampled to
    `samples` rows in all (every row when fewer)."""
    train, held = [], []
    for path in paths:
        with np.load(path) as z:
            tid = np.full(len(z["states"]), mjx_envs.task_id(str(z["task"])), np.int32)
            envs = int(z["env"].max()) + 1
            if not 0 < held_out_envs < envs:
                raise ValueError(f"--held-out-envs {held_out_envs}: {path} has {envs} envs; "
                                 f"hold out 1 to {envs - 1}")
            out = z["env"] >= envs - held_out_envs
            rows = (z["states"].astype(np.float32), tid, z["success"].astype(np.float32))
        train.append(tuple(r[~out] for r in rows)), held.append(tuple(r[out] for r in rows))
    pool, held = (tuple(np.concatenate(c) for c in zip(*part)) for part in (train, held))
    if samples < len(pool[0]):
        pick = np.random.default_rng(seed).choice(len(pool[0]), samples, replace=False)
        pool = tuple(r[np.sort(pick)] for r in pool)
    return pool, held


def replay_tasks(paths) -> list[str]:
    tasks = []
    for path in paths:
        if not os.path.isfile(path):
            raise ValueError(f"--data: no file {path!r} (python -m experiments.success_replay "
                             "writes them)")
        with np.load(path) as z:
            missing = {"states", "success", "env", "task"} - set(z.files)
            if missing:
                raise ValueError(f"--data {path}: no {', '.join(sorted(missing))} (not a file "
                                 "of experiments.success_replay)")
            tasks.append(mjx_envs.canonical_task(str(z["task"])))
    return tasks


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
    p.add_argument("--data", nargs="+", metavar="FILE",
                   help="replay files (experiments.success_replay) instead of rollouts")
    p.add_argument("--samples", type=int, default=50_000, help="--data: training rows")
    p.add_argument("--held-out-envs", type=int, default=4, help="--data: per file")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    tasks = replay_tasks(a.data) if a.data else a.tasks
    check_trainable(tasks)
    # the rollouts' held-out set: the scripted classifier's, and a check of a replay one
    scripted_held = dataset(tasks, a.sources, max(1, a.episodes // 4), a.seed + 1000)
    if a.data:
        train_data, held_out = replay_dataset(a.data, a.samples, a.held_out_envs, a.seed)
    else:
        train_data, held_out = dataset(tasks, a.sources, a.episodes, a.seed), scripted_held
    params, loss = fit_classifier(*train_data, epochs=a.epochs, seed=a.seed)
    report = {"out": a.out, "tasks": tasks,
              "sources": ["replay: " + " ".join(map(os.path.basename, a.data))] if a.data
              else a.sources,
              "final_bce": loss, "train": error_rates(params, *train_data),
              "held_out": error_rates(params, *held_out),
              "held_out_per_task": per_task(params, held_out, tasks)}
    if a.data:
        report["scripted_held_out"] = error_rates(params, *scripted_held)
        report["scripted_held_out_per_task"] = per_task(params, scripted_held, tasks)
    save_params(a.out, params, report)


def per_task(params, data, tasks) -> dict:
    return {t: error_rates(params, *(d[data[1] == mjx_envs.task_id(t)] for d in data))
            for t in tasks}


if __name__ == "__main__":
    main()
