"""Replay data for a success classifier trained the paper's way (Sec. 4.3: 50k offline samples
from the replay buffer over the 8 tasks): one paper-like FAC run per task (`weak` policy, state
VIP, ground-truth success; `--set` changes it), its replay's next states labelled with the
env's own success flag, written as OUT/TASK.npz (`states` [N, 39], `success` [N], `env` [N]:
which of the run's envs made the row, `task`). OUT/runs/TASK/ holds each run (config.json,
metrics.csv, checkpoint.npz); a stopped call resumes where it stopped.

    python -m experiments.success_replay --out DIR --frames 30000 --set agent.hidden_dim=256
    python -m priors.learned_success --data DIR/*.npz --out success-replay.msgpack
"""

from __future__ import annotations

import argparse
import json
import os
import time

import jax
import numpy as np

import mjx_envs
from fac_jax import buffers, run_files
from fac_jax.config import TrainConfig, parse_sets, replace_paths, resolve
from fac_jax.runner import train_to_dir
from fac_jax.settings import add_set_argument
from fac_jax.sweep.grids import MAIN_PRIOR, MAIN_VALUE
from fac_jax.train import make_train

def task_config(task: str, frames: int, seed: int, sets: dict) -> TrainConfig:
    """The paper-like FAC on state at `frames`, its replay holding the whole run."""
    base = TrainConfig(task=task, frames=frames, seed=seed, obs_type="state")
    cfg = replace_paths(base, MAIN_PRIOR | MAIN_VALUE["state"] | {"prior.success": "ground_truth"})
    cfg = replace_paths(cfg, sets)
    if "replay_size" in sets:
        return cfg
    return replace_paths(cfg, {"replay_size": -(-cfg.frames // cfg.action_repeat)})


def _finished(run: str, cfg: TrainConfig) -> bool:
    rows = run_files.read_rows(os.path.join(run, "metrics.csv"))
    return bool(rows) and rows[-1]["frames"] >= cfg.frames


def replay_of(cfg: TrainConfig, run: str):
    """Trains `cfg` into `run` (resuming a stopped run there) -> its final replay."""
    ckpt = os.path.join(run, "checkpoint.npz")
    if not _finished(run, cfg):
        train_to_dir(cfg, run, resume=os.path.exists(ckpt), video=False, progress=False)
    template = jax.eval_shape(make_train(cfg).init, jax.random.key(0))
    ts, _, _ = run_files.load_checkpoint(ckpt, template)
    return ts.replay


def collect_task(task: str, out: str, frames: int, seed: int, sets: dict) -> dict:
    cfg = task_config(task, frames, seed, sets)
    t0 = time.perf_counter()
    replay = replay_of(cfg, os.path.join(out, "runs", task))
    states, success = buffers.labelled_states(replay)
    env = np.repeat(np.arange(cfg.num_envs), len(states) // cfg.num_envs)
    np.savez_compressed(os.path.join(out, f"{task}.npz"), states=states.astype(np.float32),
                        success=success, env=env, task=task)
    return {"task": task, "rows": int(len(states)), "positives": int(success.sum()),
            "frames": cfg.frames, "seed": seed, "seconds": round(time.perf_counter() - t0, 1)}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True)
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.PAPER_TASKS))
    p.add_argument("--frames", type=int, default=30_000)
    p.add_argument("--seed", type=int, default=1)
    add_set_argument(p)
    a = p.parse_args(argv)
    sets = parse_sets(a.set)
    try:  # bad input refused before any run
        for task in a.tasks:
            resolve(task_config(task, a.frames, a.seed, sets))
    except ValueError as e:
        p.error(str(e))
    os.makedirs(a.out, exist_ok=True)
    for task in a.tasks:
        if os.path.exists(os.path.join(a.out, f"{task}.npz")):
            continue
        print(json.dumps(collect_task(task, a.out, a.frames, a.seed, sets)), flush=True)


if __name__ == "__main__":
    main()
