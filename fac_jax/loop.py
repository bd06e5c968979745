"""The one host loop of `fac train` and `fac sweep`: chunks of jitted iterations, an
evaluation after each, one metrics row per run, checkpoints and a deadline stop, resume from a
checkpoint. Runs are stacked on a leading axis (`fac train`: an axis of one run).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import jax
import numpy as np

from fac_jax import run_files


@dataclasses.dataclass(frozen=True)
class Chunks:
    """A program's compiled pieces. `iterate(ts) -> (ts, metrics [runs, sub, ...])`: `sub`
    iterations of every run; `evaluate(ts, iteration) -> {name: [runs]}`; `chunk` iterations
    (a multiple of `sub`) between evaluations, `total` in all (0: evaluate only, e.g. a
    behaviour-cloned actor); `per_iter` frames per iteration of one run."""
    iterate: Callable | None
    evaluate: Callable
    sub: int
    chunk: int
    total: int
    per_iter: int


class Saver:
    """When a checkpoint is written: after a chunk once `every_s` have passed since the last
    one, and at a deadline stop if the newest chunk is not saved yet (`save_if_behind`).
    `out_of_time()`: the next chunk and its checkpoint would end past `deadline` (a
    `time.perf_counter()` value; None: never)."""

    def __init__(self, path, ts, deadline=None, every_s: float = 0.0):
        self.path, self.deadline, self.every_s = path, deadline, every_s
        self.saved_at = self.chunk_end = time.perf_counter()
        self.chunk_s = 0.0
        # until one is timed, assume a checkpoint writes at 0.5 GB/s
        self.save_s = sum(x.nbytes for x in jax.tree.leaves(ts) if hasattr(x, "nbytes")) / 0.5e9

    def out_of_time(self) -> bool:
        return (self.deadline is not None
                and time.perf_counter() + self.chunk_s + self.save_s > self.deadline)

    def after_chunk(self, ts, it, wall):
        self.chunk_end = time.perf_counter()
        if self.chunk_end - self.saved_at >= self.every_s:
            run_files.save_checkpoint(self.path, ts, it, wall)
            self.saved_at = time.perf_counter()
            self.save_s = self.saved_at - self.chunk_end

    def save_if_behind(self, ts, it, wall):
        if self.saved_at < self.chunk_end:  # the newest chunk is not in the checkpoint
            run_files.save_checkpoint(self.path, ts, it, wall)


def resume(ckpt: str, template, csv_paths: list[str], per_iter: int):
    """-> (train state, iterations done, wall time so far, each run's metrics rows so far):
    the checkpoint's state, and the rows of each run's metrics.csv it covers (rows written
    after it, by a run killed before its next checkpoint, are dropped)."""
    ts, it, wall0 = run_files.load_checkpoint(ckpt, template)
    rows = [[x for x in run_files.read_rows(p) if int(x["frames"]) <= it * per_iter]
            for p in csv_paths]
    return ts, it, wall0, rows


def row_of(m, ev, i: int, frames: int, wall: float) -> dict:
    """Run `i`'s metrics row (`m`: the chunk's training metrics, None when only evaluated)."""
    if m is None:
        return {"frames": frames, "wall_time_s": wall,
                "eval_success_rate": float(ev["eval_success_rate"][i]),
                "eval_return": float(ev["eval_return"][i])}
    pick = lambda t: jax.tree.map(lambda x: x[i], t)  # noqa: E731
    return run_files.metrics_row(pick(m), pick(ev), frames, wall)


def train_loop(c: Chunks, ts, it: int, t0: float, rows: list[list[dict]], *, saver: Saver,
               show, after_eval: Callable, stop_after_chunks: int | None = None):
    """Runs chunks from iteration `it` until `c.total` -> (ts, it, finished). After each chunk
    (and once, if `c.total` is 0): evaluate, append each run's row to `rows[i]`, call
    `after_eval(ts, new_rows, frames)` (files, logs; it returns the row `show` prints, with
    this call's frames/s),
    then checkpoint through `saver` unless finished. Stops unfinished after
    `stop_after_chunks` chunks (as a kill would), or, checkpointed, before a chunk that would
    end past the saver's deadline (the first chunk, which compiles, always runs). `t0`: the
    `time.perf_counter()` at which the run's wall time was 0."""
    chunks, wall = 0, time.perf_counter() - t0
    t_call, it_call = time.perf_counter(), it

    def rate():  # frames/s of all runs in this call
        return len(rows) * (it - it_call) * c.per_iter / max(time.perf_counter() - t_call, 1e-9)

    while True:
        m = None
        if it < c.total:
            killed = stop_after_chunks is not None and chunks >= stop_after_chunks
            if killed or (chunks > 0 and saver.out_of_time()):
                if not killed:
                    saver.save_if_behind(ts, it, wall)
                return ts, it, False
            chunks += 1
            t_chunk, parts = time.perf_counter(), []
            for _ in range(c.chunk // c.sub):
                ts, part = c.iterate(ts)
                parts.append(jax.device_get(part))
                it += c.sub
                show.update(it * c.per_iter, rate())
            m = jax.tree.map(lambda *xs: np.concatenate(xs, axis=1), *parts)
            saver.chunk_s = time.perf_counter() - t_chunk  # the latest (the first compiles)
        ev = jax.device_get(c.evaluate(ts, it))
        wall = time.perf_counter() - t0
        frames = it * c.per_iter
        new = [row_of(m, ev, i, frames, wall) for i in range(len(rows))]
        for r, x in zip(rows, new):
            r.append(x)
        line = after_eval(ts, new, frames)
        show.update(frames, rate(), float(np.mean([x["eval_success_rate"] for x in new])))
        show.row(line, rate())
        if it >= c.total:
            return ts, it, True
        saver.after_chunk(ts, it, wall)
