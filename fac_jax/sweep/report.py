"""A sweep's outputs from its run folders: summary.csv (one row per run and eval point),
one figure per sweep (a panel per task: success rate vs frames, mean and min-max over seeds),
and report.md (final success per task and variant, frames to 100%, wall time, runs per
device-hour)."""

from __future__ import annotations

import json
import os

import numpy as np

from fac_jax.sweep.execute import run_dir
from fac_jax.sweep.programs import Run
from fac_jax import run_files

SUMMARY_FIELDS = ("task", "variant", "method", "seed", "run", "status", "program") + \
    run_files.CSV_FIELDS


def collect(out: str, runs: list[Run]) -> list[dict]:
    rows = []
    for r in runs:
        d = run_dir(out, r)
        status_path = os.path.join(d, "status.json")
        if not os.path.exists(status_path):
            continue
        with open(status_path) as f:
            status = json.load(f)
        for m in run_files.read_rows(os.path.join(d, "metrics.csv")):
            rows.append({"task": r.task, "variant": r.variant, "method": r.method, "seed": r.seed,
                         "run": r.name, "status": status["status"],
                         "program": status["program"], **m,
                         "_wall_per_run": status["wall_time_s_per_run"],
                         "_device": status["device"], "_devices": status["devices"],
                         "_span": (status.get("program_start_unix"),
                                   status.get("program_end_unix"))})
    return rows


def write_summary(out: str, rows: list[dict]) -> str:
    path = os.path.join(out, "summary.csv")
    run_files.write_csv(path, SUMMARY_FIELDS, rows)
    return path


def _curves(rows, task, variant):
    """{seed: (frames, success)} of the runs that did not fail."""
    by = {}
    for r in rows:
        if r["task"] == task and r["variant"] == variant and r["status"] == "done":
            by.setdefault(r["seed"], []).append((r["frames"], r["eval_success_rate"]))
    return {s: tuple(np.array(v) for v in zip(*sorted(pts))) for s, pts in by.items()}


def plot(out: str, rows: list[dict], name: str, tasks, variants) -> str:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(tasks)
    cols = min(n, 4)
    fig, axes = plt.subplots(-(-n // cols), cols, figsize=(3.2 * cols, 2.6 * -(-n // cols)),
                             dpi=120, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, task in zip(axes.flat, tasks):
        for j, v in enumerate(variants):
            curves = _curves(rows, task, v)
            if not curves:
                continue
            c = colors[j % len(colors)]
            frames = [f for f, _ in curves.values()]
            if all(len(f) == 1 for f in frames):  # evaluated, not trained: a level
                ys = np.array([s[0] for _, s in curves.values()])
                ax.axhline(ys.mean(), color=c, ls="--", label=v)
                continue
            k = min(len(f) for f in frames)
            x = frames[0][:k]
            ys = np.stack([s[:k] for _, s in curves.values()])
            ax.plot(x, ys.mean(0), color=c, label=v)
            ax.fill_between(x, ys.min(0), ys.max(0), color=c, alpha=0.2)
        ax.set(title=task, xlabel="frames", ylabel="success rate", ylim=(-0.05, 1.05))
        ax.set_xlim(left=0)  # from 0 frames; a curve starts at its first evaluation
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if labels:  # none while no run has an evaluation yet (a sweep stopped early)
        # as many legend columns as the figure is wide; saved with its bounding box, so every
        # variant's name shows whole however many there are
        fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                   ncol=min(len(labels), 2 * cols), fontsize=7, frameon=False)
    fig.tight_layout()
    path = os.path.join(out, f"{name}.png")
    run_files.replace_file(path, lambda f: fig.savefig(f, format="png", bbox_inches="tight"),
                           "wb")
    plt.close(fig)
    return path


def _fmt(xs):
    xs = np.asarray(xs, float)
    return "-" if xs.size == 0 else f"{xs.mean():.2f} ± {xs.std():.2f}"


def device_seconds(runs: list[tuple]) -> float:
    """Device time of runs given as (wall per run, devices, (program start, end)): when every
    run says when its program ran, the time during which any program ran times its devices
    (programs side by side on the same devices count once); else (older status files) each
    run's wall time times its devices, summed."""
    if any(start is None for _, _, (start, _) in runs):
        return sum(w * n for w, n, _ in runs)
    total, reach = 0.0, -np.inf
    for start, end, n in sorted({(s, e, n) for _, n, (s, e) in runs}):
        if end > reach:
            total += (end - max(start, reach)) * n
            reach = end
    return total


def write_report(out: str, rows: list[dict], name: str, description: str, tasks, variants,
                 figure: str, total_runs: int) -> str:
    lines = [f"# Sweep `{name}`", "", description, "",
             f"![success rate vs frames]({os.path.basename(figure)})", ""]
    devices = sorted({(r["_device"], r["_devices"]) for r in rows})
    runs_done = {r["run"]: r for r in rows}
    failed = sorted({r["run"] for r in rows if r["status"] == "failed"})
    lines += [f"Runs finished: {len(runs_done)} of {total_runs}"
              + (f"; failed (diverged): {', '.join(failed)}" if failed else "") + ".",
              "Devices: " + ", ".join(f"{n} x {d}" for d, n in devices) + ".", ""]
    head = "| variant | " + " | ".join(tasks) + " | mean |"
    sep = "|" + "---|" * (len(tasks) + 2)
    lines += ["## Final success rate (mean ± std over seeds)", "", head, sep]
    for v in variants:
        cells, means = [], []
        for t in tasks:
            finals = [c[1][-1] for c in _curves(rows, t, v).values()]
            cells.append(_fmt(finals))
            if finals:
                means.append(np.mean(finals))
        lines.append(f"| {v} | " + " | ".join(cells) + f" | {_fmt(means).split(' ')[0]} |")
    lines += ["", "## Frames to 100% eval success (median over seeds that got there; n/N)", "",
              head.replace(" mean |", ""), sep[:-4]]
    for v in variants:
        cells = []
        for t in tasks:
            curves = _curves(rows, t, v)
            hit = [f[np.argmax(s >= 1.0)] for f, s in curves.values() if (s >= 1.0).any()]
            cells.append(f"{int(np.median(hit))} ({len(hit)}/{len(curves)})" if hit else
                         f"- (0/{len(curves)})")
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    walls = {r["run"]: (r["_wall_per_run"], r["_devices"], r["_span"]) for r in rows}
    if walls:
        per_run = np.array([w for w, _, _ in walls.values()])
        device_s = device_seconds(list(walls.values()))
        lines += ["", "## Cost", "",
                  f"- wall time per run (its program's wall time / runs in it): "
                  f"{per_run.mean():.1f} s mean",
                  f"- runs per device-hour: {len(walls) / (device_s / 3600):.1f}",
                  f"- total device time: {device_s / 3600:.2f} device-hours (programs side "
                  "by side counted once where their status files say when they ran)"]
    path = os.path.join(out, "report.md")
    run_files.replace_file(path, lambda f: f.write("\n".join(lines) + "\n"))
    return path
