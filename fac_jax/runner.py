"""`fac train`'s edges around `make_train` and the shared host loop (`fac_jax.loop`):
the output folder, resume checks, TensorBoard, the plot and the evaluation video.

Outputs in `out/`: config.json, metrics.csv, TensorBoard events (tb/), with `wandb` a
Weights & Biases run (wandb/, wandb-id), success.png,
eval.mp4 (eval.gif without an MP4 encoder), checkpoint.npz (full TrainState, buffers
included; `resume=True` continues from it and ends where the uninterrupted run would have,
bitwise on CPU).
"""

from __future__ import annotations

import dataclasses
import os
import time

import jax

from fac_jax import loop
from fac_jax.config import TrainConfig
from fac_jax.loggers import check_wandb, open_loggers
from fac_jax.progress import Progress, sub_chunk
from fac_jax.run_files import (config_json, eval_key, eval_schedule, plot_success, plot_terms,
                               same_config, save_checkpoint, write_rows, write_text)
from fac_jax.train import make_train
from fac_jax.video import write_eval_video


def train_to_dir(cfg: TrainConfig, out: str, *, resume: bool = False, video: bool = True,
                 progress: bool = True, stop_after_chunks: int | None = None,
                 envs=None, video_size: int = 256, video_episodes: int = 4,
                 bar: bool | None = None, json_lines: bool | None = None,
                 wandb: bool = False, wandb_project: str = "fac-jax") -> list[dict]:
    """Runs (or resumes) `cfg` into `out`; returns the metrics rows. `stop_after_chunks`
    stops early as a kill would (tests use it). `envs`: (train_env, eval_env) for
    `make_train`, e.g. Meta-World's Sawyer envs (`mjx_envs.sawyer`); no resume, no video then. The video
    (`fac_jax.video`): `video_episodes` episodes at `video_size` pixels. `bar`: a progress
    bar (default: when stdout is a terminal); with `progress`, each evaluation is printed as
    a JSON line (`json_lines`, default: when stdout is not a terminal) or a short line.
    `wandb`: also log the evaluation rows to Weights & Biases (`fac_jax.loggers`)."""
    if envs is not None and resume:
        raise ValueError("--resume with given envs: a stateful (host) env cannot be restored "
                         "from a checkpoint")
    if wandb:
        check_wandb()
    ckpt = _check_out(cfg, out, resume)  # before any env is built
    # one run's unbatched program (it compiles sooner than `make_train(cfg, runs=1)` and
    # computes the same up to float rounding), made before `out` is: a bad config writes nothing
    trainer = make_train(cfg, envs=envs)
    _write_config(cfg, out)
    per_iter = trainer.frames_per_iteration
    chunk, total = eval_schedule(cfg, per_iter)
    sub = sub_chunk(chunk)  # progress between evaluations, one compiled program
    one = lambda tree: jax.tree.map(lambda x: x[None], tree)  # noqa: E731
    iterate_j = jax.jit(lambda ts: (lambda t, m: (t, one(m)))(*trainer.iterate(ts, sub)),
                        donate_argnums=0)
    eval_j = jax.jit(lambda ts, key: one(trainer.evaluate(ts, key)))
    ts = jax.jit(trainer.init)(jax.random.key(cfg.seed))
    it, wall0, rows = 0, 0.0, [[]]
    csv_path = os.path.join(out, "metrics.csv")
    if resume:
        ts, it, wall0, rows = loop.resume(ckpt, ts, [csv_path], per_iter)
    logs = open_loggers(out, dataclasses.asdict(cfg), wandb=wandb, project=wandb_project,
                        resume=resume)

    def after_eval(ts, new, frames):
        write_rows(csv_path, rows[0])
        logs.log(new[0], frames)
        return new[0]

    show = Progress(total * per_iter, cfg.task, enabled=progress, bar=bar,
                    done_frames=it * per_iter, json_lines=json_lines)
    evaluate = lambda ts, it: eval_j(ts, eval_key(cfg.seed, it))  # noqa: E731
    chunks = loop.Chunks(iterate=iterate_j, evaluate=evaluate,
                         sub=sub, chunk=chunk, total=total, per_iter=per_iter)
    ts, it, finished = loop.train_loop(
        chunks, ts, it, time.perf_counter() - wall0, rows, saver=loop.Saver(ckpt, ts),
        show=show, after_eval=after_eval, stop_after_chunks=stop_after_chunks)
    show.close()
    logs.close()
    rows = rows[0]
    if not finished:
        return rows
    save_checkpoint(ckpt, ts, it, rows[-1]["wall_time_s"])
    plot_success(rows, os.path.join(out, "success.png"), cfg.task)
    plot_terms(rows, os.path.join(out, "terms.png"), cfg.task)
    if video and envs is None:  # the video renders our MJX port
        write_eval_video(cfg, ts.agent, os.path.join(out, "eval"), video_size, video_episodes)
    return rows


def _check_out(cfg: TrainConfig, out: str, resume: bool) -> str:
    """Checks `out` against a run already there (--resume needs the same config and a
    checkpoint; without it, no run may be there); writes nothing. -> the checkpoint's path."""
    ckpt = os.path.join(out, "checkpoint.npz")
    if resume:
        if not os.path.exists(ckpt):
            raise FileNotFoundError(f"--resume: no checkpoint in {out}")
        if not same_config(os.path.join(out, "config.json"), config_json(cfg)):
            raise ValueError(f"--resume: {out}/config.json differs from this config")
    elif os.path.exists(ckpt):
        raise FileExistsError(f"{out} holds a run; pass --resume or choose another --out")
    return ckpt


def _write_config(cfg: TrainConfig, out: str) -> None:
    os.makedirs(out, exist_ok=True)
    write_text(os.path.join(out, "config.json"), config_json(cfg))


def summary(rows: list[dict], out: str) -> dict:
    """The end-of-run line of `fac train`: final and best success, frames, wall time, files."""
    if not rows:
        return {"out": out, "frames": 0}
    best = max(rows, key=lambda r: r["eval_success_rate"])
    files = sorted(f for f in os.listdir(out)
                   if f not in ("tb", "wandb") and not f.endswith(".tmp"))
    return {"out": out, "frames": int(rows[-1]["frames"]),
            "final_success": rows[-1]["eval_success_rate"],
            "best_success": best["eval_success_rate"], "best_at_frames": int(best["frames"]),
            "wall_time_s": round(rows[-1]["wall_time_s"], 1), "files": files}
