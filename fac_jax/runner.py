"""The host loop around `make_train`: logging, evaluation, checkpoints, plot and video. The
only place with side effects; the training itself is the pure `run`.

Outputs in `out/`: config.json, metrics.csv, TensorBoard events (tb/), success.png,
eval.mp4 (eval.gif without an MP4 encoder), checkpoint.npz (full TrainState, buffers included; `resume=True` continues from it
and ends where the uninterrupted run would have, bitwise on CPU).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import time

import jax
import jax.numpy as jnp
import numpy as np

from fac_jax.config import TrainConfig, validate
from fac_jax.progress import Progress, sub_chunk
from fac_jax.train import make_train
from fac_jax.video import write_eval_video

CSV_FIELDS = ("frames", "eval_success_rate", "eval_return", "wall_time_s", "train_episodes",
              "train_success_rate", "critic_loss", "actor_loss", "l_reg", "l_succ", "q",
              "reward", "prior_success", "success_buffer", "diverged")


def save_checkpoint(path: str, ts, iteration: int, wall: float) -> None:
    """Writes beside the previous checkpoint, then replaces it (a kill mid-save keeps the
    previous one), unless the disk cannot hold both: then the previous one goes first."""
    import shutil
    import sys

    leaves = jax.tree.leaves(ts)
    arrays = {f"l{i}": np.asarray(jax.random.key_data(x) if _is_key(x) else x)
              for i, x in enumerate(leaves)}
    tmp = path + ".tmp.npz"
    need = sum(a.nbytes for a in arrays.values()) + (1 << 20)
    if os.path.exists(path) and shutil.disk_usage(os.path.dirname(path) or ".").free < need:
        print(f"fac: {need / 1e9:.1f} GB checkpoint: too little disk space to keep the "
              f"previous one while writing; replacing {path} in place", file=sys.stderr)
        os.remove(path)
    np.savez(tmp, iteration=iteration, wall=wall, **arrays)
    os.replace(tmp, path)


def load_checkpoint(path: str, template):
    with np.load(path) as z:
        leaves, treedef = jax.tree.flatten(template)
        new = []
        for i, x in enumerate(leaves):
            v = z[f"l{i}"]
            new.append(jax.random.wrap_key_data(jnp.asarray(v)) if _is_key(x) else
                       jnp.asarray(v, dtype=x.dtype))
        return jax.tree.unflatten(treedef, new), int(z["iteration"]), float(z["wall"])


def _is_key(x) -> bool:
    return hasattr(x, "dtype") and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def config_json(cfg: TrainConfig) -> str:
    """The config.json text of a run (`fac train` and `fac sweep` write the same)."""
    return json.dumps(dataclasses.asdict(cfg), indent=2, sort_keys=True)


def eval_schedule(cfg: TrainConfig, frames_per_iteration: int) -> tuple[int, int]:
    """-> (iterations per evaluation interval, total iterations). Intervals are of equal
    length (one compiled program), so a run may end up to one iteration per interval past
    cfg.frames."""
    n_evals = max(1, math.ceil(cfg.frames / cfg.eval_every_frames))
    chunk = max(1, math.ceil(math.ceil(cfg.frames / frames_per_iteration) / n_evals))
    return chunk, chunk * n_evals


def eval_key(seed: int, iteration: int) -> jax.Array:
    """The evaluation key after `iteration` iterations: `fac train` and `fac sweep` agree."""
    return jax.random.fold_in(jax.random.key(seed + 1), iteration)


def metrics_row(m: dict, ev: dict, frames: int, wall: float) -> dict:
    """One metrics.csv row from one run's per-iteration metrics `m` (host arrays) since the
    last row and its evaluation `ev`."""
    upd = m["updated"] > 0
    done = m["episodes_done"].sum()
    row = {"frames": int(frames), "eval_success_rate": float(ev["eval_success_rate"]),
           "eval_return": float(ev["eval_return"]), "wall_time_s": float(wall),
           "train_episodes": int(done),
           "train_success_rate": float(m["episode_success"].sum() / max(done, 1)),
           "reward": float(m["reward"].mean()), "prior_success": float(m["prior_success"].mean()),
           "success_buffer": int(m["success_buffer"][-1]), "diverged": int(m["diverged"].sum())}
    for k in ("critic_loss", "actor_loss", "l_reg", "l_succ", "q"):
        row[k] = float(m[k][upd].mean()) if upd.any() else float("nan")
    return row


def train(cfg: TrainConfig, out: str, *, resume: bool = False, video: bool = True,
          progress: bool = True, stop_after_chunks: int | None = None,
          envs=None, video_size: int = 256, video_episodes: int = 4,
          bar: bool | None = None) -> list[dict]:
    """Runs (or resumes) `cfg` into `out`; returns the metrics rows. `stop_after_chunks`
    stops early as a kill would (tests use it). `envs`: (train_env, eval_env) for
    `make_train`, e.g. a host env (`mjx_envs.host`); no resume, no video then. The video
    (`fac_jax.video`): `video_episodes` episodes at `video_size` pixels. `bar`: a progress
    bar (default: when stdout is a terminal); JSON rows are printed with `progress`."""
    validate(cfg)
    if envs is not None and resume:
        raise ValueError("--resume with given envs: a stateful (host) env cannot be restored "
                         "from a checkpoint")
    os.makedirs(out, exist_ok=True)
    cfg_path = os.path.join(out, "config.json")
    cfg_json = config_json(cfg)
    ckpt = os.path.join(out, "checkpoint.npz")
    if resume:
        if not os.path.exists(ckpt):
            raise FileNotFoundError(f"--resume: no checkpoint in {out}")
        with open(cfg_path) as f:
            if json.loads(f.read()) != json.loads(cfg_json):
                raise ValueError(f"--resume: {cfg_path} differs from this config")
    elif os.path.exists(ckpt):
        raise FileExistsError(f"{out} holds a run; pass --resume or choose another --out")
    with open(cfg_path, "w") as f:
        f.write(cfg_json)

    init, run, evaluate = make_train(cfg, envs=envs)
    per_iter = run.frames_per_iteration
    chunk, total = eval_schedule(cfg, per_iter)
    run_j = jax.jit(run, static_argnums=1, donate_argnums=0)
    eval_j = jax.jit(evaluate)
    ts = jax.jit(init)(jax.random.key(cfg.seed))
    it, wall0 = 0, 0.0
    rows = read_rows(os.path.join(out, "metrics.csv")) if resume else []
    if resume:
        ts, it, wall0 = load_checkpoint(ckpt, ts)
        rows = [r for r in rows if int(r["frames"]) <= it * per_iter]
    writer = _tb(out)
    t0 = time.perf_counter() - wall0
    chunks = 0
    sub = sub_chunk(chunk)  # progress between evaluations, one compiled program
    show = Progress(total * per_iter, cfg.task, enabled=progress, bar=bar,
                    done_frames=it * per_iter)
    t_run, it_run = time.perf_counter(), it

    def rate(it):  # frames/s of this call
        return (it - it_run) * per_iter / (time.perf_counter() - t_run)

    while it < total and (stop_after_chunks is None or chunks < stop_after_chunks):
        chunks += 1
        parts = []
        for _ in range(chunk // sub):
            ts, m = run_j(ts, sub)
            parts.append(jax.device_get(m))
            it += sub
            show.update(it * per_iter, rate(it))
        m = jax.tree.map(lambda *xs: np.concatenate(xs), *parts)
        ev = jax.device_get(eval_j(ts, eval_key(cfg.seed, it)))
        row = metrics_row(m, ev, it * per_iter, time.perf_counter() - t0)
        rows.append(row)
        write_rows(os.path.join(out, "metrics.csv"), rows)
        if writer is not None:
            for k, v in row.items():
                if k != "frames":
                    writer.add_scalar(k, v, row["frames"])
            writer.flush()
        save_checkpoint(ckpt, ts, it, row["wall_time_s"])
        show.update(it * per_iter, rate(it), row["eval_success_rate"])
        show.row(row)
    show.close()
    if it < total:
        return rows
    plot_success(rows, os.path.join(out, "success.png"), cfg.task)
    if video and envs is None:  # the video renders our MJX port
        write_eval_video(cfg, ts.agent, os.path.join(out, "eval"), video_size, video_episodes)
    return rows


def summary(rows: list[dict], out: str) -> dict:
    """The end-of-run line of `fac train`: final and best success, frames, wall time, files."""
    if not rows:
        return {"out": out, "frames": 0}
    best = max(rows, key=lambda r: r["eval_success_rate"])
    files = sorted(f for f in os.listdir(out) if f != "tb" and not f.endswith(".tmp"))
    return {"out": out, "frames": int(rows[-1]["frames"]),
            "final_success": rows[-1]["eval_success_rate"],
            "best_success": best["eval_success_rate"], "best_at_frames": int(best["frames"]),
            "wall_time_s": round(rows[-1]["wall_time_s"], 1), "files": files}


def read_rows(path):
    """metrics.csv rows as numbers: whole numbers as int (so a rewritten row reads as it was
    written), "" (a field a row lacks) as NaN, the rest float."""
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [{k: _number(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _number(v: str):
    if v == "":
        return float("nan")
    try:
        return int(v)
    except ValueError:
        return float(v)


def write_rows(path, rows):
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in CSV_FIELDS})
    os.replace(tmp, path)


def _tb(out):
    try:
        from tensorboardX import SummaryWriter
    except ImportError:
        return None
    return SummaryWriter(os.path.join(out, "tb"))


def plot_success(rows, path, task):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4, 3), dpi=120)
    ax.plot([r["frames"] for r in rows], [r["eval_success_rate"] for r in rows], marker="o")
    ax.set(xlabel="frames", ylabel="success rate", title=task, ylim=(-0.05, 1.05))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
