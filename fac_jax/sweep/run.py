"""`run_grid`: every missing run of a grid into an output folder, then its summary, figure
and report."""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ThreadPoolExecutor

import jax

from fac_jax.progress import format_sweep_done, format_sweep_plan, json_output
from fac_jax.sweep import processes
from fac_jax.sweep.execute import (check_run_dirs, is_done, make_mesh, plot_runs, run_program,
                                   runs_that_fit)
from fac_jax.sweep.grids import Grid, load_grid
from fac_jax.sweep.programs import Program, Run, expand, group, share
from fac_jax.sweep.report import collect, plot, write_report, write_summary


def run_grid(grid: str | Grid, out: str, *, tasks=None, seeds: int | None = None,
             frames: int | None = None, overrides: dict | None = None,
             max_runs_per_program: int = 64, devices=None, progress: bool = True,
             stop_after_programs: int | None = None, stop_after_chunks: int | None = None,
             time_limit_s: float | None = None, checkpoint_every_s: float = 0.0,
             json_lines: bool | None = None) -> dict:
    """Runs every missing run of `grid` into `out`; writes summary.csv, GRID.png, report.md.
    Every config is validated before anything compiles. `stop_after_programs` /
    `stop_after_chunks` (per program) stop early as a kill would (tests use them).
    `time_limit_s`: stop, checkpointed, before an evaluation chunk that would end later than
    this many seconds from the start (a program's first chunk, which compiles, always runs);
    rerun to resume. `checkpoint_every_s`: the least time between checkpoints (0: after
    every evaluation chunk; large pixel programs write GBs per checkpoint). With `progress`,
    the plan, each evaluation and the outputs are printed as JSON lines (`json_lines`,
    default: when stdout is not a terminal) or as short lines."""
    g = load_grid(grid) if isinstance(grid, str) else grid
    runs = expand(g, tasks, seeds, frames, overrides)
    index, count = jax.process_index(), jax.process_count()
    if time_limit_s is not None and (time_limit_s <= 0 or count > 1):
        raise ValueError(f"time_limit_s must be > 0 and needs one process (processes would "
                         f"stop at different chunks); got {time_limit_s} with {count}")
    if checkpoint_every_s < 0:
        raise ValueError(f"checkpoint_every_s must be >= 0, got {checkpoint_every_s}")
    os.makedirs(out, exist_ok=True)
    processes.check_shared_out(out)
    check_run_dirs(out, runs)
    mesh = make_mesh(devices)
    todo = [r for r in runs if not is_done(out, r)]
    processes.check_same_todo([r.name for r in todo])
    processes.barrier("fac-sweep-todo")  # nobody writes a status before everyone has read them
    # max_runs is per process; each process takes its share of every program
    # programs no larger than the devices hold (estimated per structure, before any compile)
    programs = group(todo, max_runs_per_program * count, devices=mesh.devices.size * count,
                     runs_that_fit=lambda cfg: runs_that_fit(cfg, mesh) * count)
    if index == 0:
        _write_plan(out, g, runs, count, mesh)
    as_json = json_output() if json_lines is None else json_lines
    if progress:
        plan = {"sweep": g.name, "runs": len(runs), "missing": len(todo),
                "programs": len(programs), "devices": mesh.devices.size} | (
                    {"process": index, "processes": count} if count > 1 else {})
        print(json.dumps(plan) if as_json else format_sweep_plan(plan), flush=True)
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + time_limit_s
    finished = _run_programs(programs, out, mesh, stop_after_programs, progress=progress,
                             stop_after_chunks=stop_after_chunks, deadline=deadline,
                             checkpoint_every_s=checkpoint_every_s, json_lines=as_json)
    processes.barrier("fac-sweep-done")
    outputs = {"programs_run": finished, "programs": len(programs),
               "complete": finished == len(programs), "wall_time_s": time.perf_counter() - t0}
    if index != 0:  # process 0 writes the sweep's outputs
        return outputs
    outputs |= _write_outputs(out, g, runs)
    if progress:
        print(json.dumps(outputs) if as_json else format_sweep_done(outputs), flush=True)
    return outputs


def _run_programs(programs: list[Program], out: str, mesh, stop_after_programs: int | None,
                  **kw) -> int:
    """Runs this process's share of each program in turn (`run_program(..., **kw)`) until
    one stops early or `stop_after_programs` have run -> how many finished."""
    index, count = jax.process_index(), jax.process_count()
    finished = 0
    # a finished program's plots are drawn by one worker thread while the next program runs
    # (matplotlib takes ~1 s per run: device time otherwise idle); waited for below
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="fac-plots") as plots:
        # every process walks every program, so they stop alike
        for k, prog in enumerate(programs):
            if stop_after_programs is not None and finished >= stop_after_programs:
                break
            mine = share(prog, index, count)
            if mine is not None and not run_program(
                    mine, out, mesh, label=program_label(mine, k, len(programs)), **kw):
                break
            if mine is not None:
                plots.submit(plot_runs, out, mine.runs)
            finished += 1
    return finished


def program_label(prog: Program, k: int, n: int) -> str:
    """How a line names program `k` (from 0) of `n`: its run's name when it has one run."""
    if len(prog.runs) == 1:
        return prog.runs[0].name
    return f"program {k + 1}/{n}, {len(prog.runs)} runs"


def _write_plan(out, g, runs, count, mesh) -> None:
    with open(os.path.join(out, "sweep.json"), "w") as f:
        json.dump({"grid": g.name, "tasks": sorted({r.task for r in runs}), "runs": len(runs),
                   "processes": count, "devices": [str(d) for d in mesh.devices.flat]}, f,
                  indent=2)


def _write_outputs(out: str, g: Grid, runs: list[Run]) -> dict:
    """summary.csv, the figure and report.md of every run of the grid finished in `out`."""
    rows = collect(out, runs)
    tasks = list(dict.fromkeys(r.task for r in runs))
    variants = [v.name for v in g.variants]
    fig = plot(out, rows, g.name, tasks, variants)
    return {"summary": write_summary(out, rows), "figure": fig,
            "report": write_report(out, rows, g.name, g.description, tasks, variants, fig,
                                   len(runs))}
