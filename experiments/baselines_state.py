"""FAC against DrQ-v2 and Brax's PPO and SAC on state observations: frames and wall time to
>= 90% evaluation success, one machine (docs/results.md, "Brax's PPO and SAC beside FAC").

    python -m experiments.baselines_state --out results/baselines-state --tasks drawer-close door-open

Per task, three `fac sweep`s (each family at its own frame budget) into OUT/GRID-TASK/;
OUT/table.md and table.csv after each: per task and variant, the first evaluation at >= 90% success
(frames, wall time) or "not within N frames". Resumable like any sweep.
"""

from __future__ import annotations

import argparse
import csv
import os

from fac_jax.sweep import Grid, Variant, run_grid
from fac_jax.sweep.grids import CORRUPTED_PRIOR
from fac_jax.run_files import read_rows

THRESHOLD = 0.9


def grids(hidden: int, fac_frames: int, ppo_frames: int, sac_frames: int) -> list[Grid]:
    """FAC (expert prior; the weak prior of `main`) and DrQ-v2 at `hidden` units, Brax PPO,
    Brax SAC; evaluated 20 times over each budget."""
    size = {"agent.hidden_dim": hidden}
    return [
        Grid("fac-drqv2", (Variant("FAC (expert)", overrides=size),
                           Variant("FAC (weak prior)", overrides=size | CORRUPTED_PRIOR),
                           Variant("DrQ-v2", method="drqv2", overrides=size)),
             seeds=1, frames=fac_frames, base={"eval_every_frames": fac_frames // 20}),
        Grid("brax-ppo", (Variant("Brax PPO", method="brax-ppo"),), seeds=1, frames=ppo_frames,
             base={"eval_every_frames": ppo_frames // 20}),
        Grid("brax-sac", (Variant("Brax SAC", method="brax-sac"),), seeds=1, frames=sac_frames,
             base={"eval_every_frames": sac_frames // 20}),
    ]


def first_at(rows: list[dict], threshold: float = THRESHOLD) -> dict | None:
    """The first metrics row at >= threshold evaluation success, if any."""
    return next((r for r in rows if r["eval_success_rate"] >= threshold), None)


def table(tasks: list[str], runs: list) -> list[dict]:
    """One row per task and variant of `runs` ((sweep folder, Run) pairs): frames / wall time
    to >= THRESHOLD, final success."""
    rows = []
    for task in tasks:
        for out, r in runs:
            if r.task != task:
                continue
            m = read_rows(os.path.join(out, "runs", r.name, "metrics.csv"))
            hit = first_at(m)
            rows.append({"task": task, "variant": r.variant, "frames_budget": r.cfg.frames,
                         "frames_to_90": int(hit["frames"]) if hit else None,
                         "wall_s_to_90": round(hit["wall_time_s"]) if hit else None,
                         "final_success": round(m[-1]["eval_success_rate"], 2) if m else None,
                         "best_success": round(max(r["eval_success_rate"] for r in m), 2)
                         if m else None,
                         "wall_s_total": round(m[-1]["wall_time_s"]) if m else None})
    return rows


def write_table(out: str, rows: list[dict]) -> None:
    with open(os.path.join(out, "table.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = ["| task | variant | frames to >= 90% | wall time to >= 90% | final / best "
             "success | budget (frames, wall) |", "|---|---|---|---|---|---|"]
    for r in rows:
        hit = (f"{r['frames_to_90']:,}", f"{r['wall_s_to_90']} s") if r["frames_to_90"] \
            is not None else (f"not within {r['frames_budget']:,}", "-")
        lines.append(f"| {r['task']} | {r['variant']} | {hit[0]} | {hit[1]} | "
                     f"{r['final_success']} / {r['best_success']} | {r['frames_budget']:,}, "
                     f"{r['wall_s_total']} s |")
    with open(os.path.join(out, "table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def main(argv=None) -> None:
    from fac_jax.sweep import expand

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="sweeps/baselines-state")
    p.add_argument("--tasks", nargs="+", default=["drawer-close", "door-open"])
    p.add_argument("--hidden", type=int, default=256, help="FAC/DrQ-v2 hidden units")
    p.add_argument("--fac-frames", type=int, default=50_000)
    p.add_argument("--ppo-frames", type=int, default=1_000_000)
    p.add_argument("--sac-frames", type=int, default=60_000)
    a = p.parse_args(argv)
    gs = grids(a.hidden, a.fac_frames, a.ppo_frames, a.sac_frames)
    # every config checked before anything runs; a task's whole table first
    jobs = [(t, g, os.path.join(a.out, f"{g.name}-{t}")) for t in a.tasks for g in gs]
    runs = [(out, r) for t, g, out in jobs for r in expand(g, [t])]
    for t, g, out in jobs:
        run_grid(g, out, tasks=[t])
        write_table(a.out, table(a.tasks, [(o, r) for o, r in runs
                                           if os.path.exists(os.path.join(o, "runs", r.name))]))
    rows = table(a.tasks, runs)
    write_table(a.out, rows)
    print(open(os.path.join(a.out, "table.md")).read())


if __name__ == "__main__":
    main()
