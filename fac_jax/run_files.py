"""A run's files and the pure helpers around them, shared by `fac train` and `fac sweep`:
config.json (`config_json`), metrics.csv (`metrics_row`, `read_rows`, `write_rows`),
checkpoint.npz (`save_checkpoint`, `load_checkpoint`: the whole TrainState, buffers included),
success.png (`plot_success`), and the evaluation schedule and keys both loops use."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os

import jax
import jax.numpy as jnp
import numpy as np

from fac_jax.config import TrainConfig, config_from_dict, upgrade_config_dict

# the gradient updates' means (NaN before the first update) and the stored reward's terms
UPDATE_FIELDS = ("critic_loss", "actor_loss", "actor_q", "l_reg", "l_succ", "alpha_l_succ",
                 "beta_l_reg", "grad_q", "grad_reg", "grad_succ", "actor_saturated", "q",
                 "q_max", "target_q", "target_q_max")
REWARD_FIELDS = ("reward", "r_success", "r_shaping", "env_reward")
CSV_FIELDS = ("frames", "eval_success_rate", "eval_return", "wall_time_s", "train_episodes",
              "train_success_rate") + UPDATE_FIELDS + REWARD_FIELDS + (
              "prior_success", "std", "success_buffer", "success_buffer_fill", "diverged")


def replace_file(path: str, write, mode: str = "w", **open_kw) -> None:
    """Writes through `write(f)` into a temporary file of this process, then moves it onto
    `path`: a reader, or another process writing the same file at once (a sweep's programs
    run side by side), never sees it half written."""
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, mode, **open_kw) as f:
        write(f)
    os.replace(tmp, path)


def write_text(path: str, text: str) -> None:
    """`text` into `path` through `replace_file`: a sweep's process that reads every run's
    config.json while another rewrites its own reads the old file or the new one, whole."""
    replace_file(path, lambda f: f.write(text))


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
            got = v.shape[:x.ndim] if _is_key(x) else v.shape  # a key's data has more axes
            if got != tuple(x.shape):
                raise ValueError(f"{path}: its state's leaf {i} has shape {v.shape}, this run's "
                                 f"{tuple(x.shape)}: a checkpoint of another config or of "
                                 "another program (one run, or a sweep's runs)")
            new.append(jax.random.wrap_key_data(jnp.asarray(v)) if _is_key(x) else
                       jnp.asarray(v, dtype=x.dtype))
        return jax.tree.unflatten(treedef, new), int(z["iteration"]), float(z["wall"])


def _is_key(x) -> bool:
    return hasattr(x, "dtype") and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def config_json(cfg: TrainConfig) -> str:
    """The config.json text of a run (`fac train` and `fac sweep` write the same)."""
    return json.dumps(dataclasses.asdict(cfg), indent=2, sort_keys=True)


def same_config(path: str, config_text: str) -> bool:
    """Whether the config.json at `path` holds the config `config_text` (`config_json`), read
    with today's field names or as today's TrainConfig: a run written before a field's rename,
    or before a field was added (it ran what the field's default does), still matches."""
    with open(path) as f:
        try:
            d = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path} is not a run's config ({e}); delete that run folder "
                             "to run it again") from e
    if upgrade_config_dict(d) == json.loads(config_text):  # also Brax trainers' configs
        return True
    try:
        return config_json(config_from_dict(d)) == config_text
    except TypeError:  # a field today's TrainConfig does not have (or another config kind)
        return False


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
           "prior_success": float(m["prior_success"].mean()), "std": float(m["std"][-1]),
           "success_buffer": int(m["success_buffer"][-1]),
           "success_buffer_fill": float(m["success_buffer_fill"][-1]),
           "diverged": int(m["diverged"].sum())}
    for k in REWARD_FIELDS:
        row[k] = float(m[k].mean())
    for k in UPDATE_FIELDS:  # max fields: the chunk's largest, the rest its mean
        v = m[k][upd]
        row[k] = float((v.max() if k.endswith("_max") else v.mean()) if upd.any() else "nan")
    return row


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


def write_csv(path: str, fields, rows) -> None:
    """`rows` (dicts) as a CSV of `fields` (a missing key: empty; others: left out), replaced
    whole (`replace_file`)."""
    def write(f):
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)

    replace_file(path, write, newline="")


def write_rows(path, rows):
    """A run's metrics.csv (`CSV_FIELDS`)."""
    write_csv(path, CSV_FIELDS, rows)


def _figure(**kw):
    """A matplotlib Figure outside pyplot's global state (safe in a worker thread)."""
    from matplotlib.figure import Figure

    return Figure(**kw)


def plot_success(rows, path, task):
    fig = _figure(figsize=(4, 3), dpi=120)
    ax = fig.subplots()
    ax.plot([r["frames"] for r in rows], [r["eval_success_rate"] for r in rows], marker="o")
    ax.set(xlabel="frames", ylabel="success rate", title=task, ylim=(-0.05, 1.05))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)


TERM_PANELS = (("reward terms (per step)", ("r_success", "r_shaping", "env_reward"), False),
               ("actor loss terms", ("actor_q", "alpha_l_succ", "beta_l_reg"), False),
               ("their pulls on the action", ("grad_q", "grad_reg", "grad_succ"), True),
               ("Q and its targets", ("q", "q_max", "target_q", "target_q_max"), False),
               ("critic loss", ("critic_loss",), True),
               ("success buffer fill, std", ("success_buffer_fill", "std"), False))


def plot_terms(rows, path, task) -> bool:
    """terms.png: the reward's terms, the actor loss's terms, Q and its targets, the critic
    loss, the success buffer's fill and the exploration std over frames (metrics.csv's
    columns). False (nothing written) when the rows carry none of them (e.g. Brax runs)."""
    def col(k):
        return np.array([r.get(k, np.nan) for r in rows], dtype=float)

    if not rows or not np.isfinite(col("critic_loss")).any():
        return False
    x = col("frames")
    fig = _figure(figsize=(3.2 * len(TERM_PANELS), 2.8), dpi=110)
    axes = fig.subplots(1, len(TERM_PANELS))
    for ax, (title, keys, log) in zip(axes, TERM_PANELS):
        for k in keys:
            ax.plot(x, col(k), marker=".", label=k)
        if log:
            ax.set_yscale("log")
        ax.set(xlabel="frames", title=title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle(task, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    return True
