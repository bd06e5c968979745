"""`run_grid`: every missing run of a grid into an output folder, then its summary, figure
and report."""

from __future__ import annotations

import json
import os
import shutil
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

import jax

from fac_jax import run_files
from fac_jax.progress import format_sweep_done, format_sweep_plan, json_output
from fac_jax.sweep import processes
from fac_jax.sweep.execute import (check_run_dirs, is_done, make_mesh, memory_estimates,
                                   plot_runs, run_config_json, run_dir, run_program,
                                   runs_that_fit)
from fac_jax.sweep.grids import Grid, load_grid
from fac_jax.sweep.programs import Program, Run, expand, group, renamed, share
from fac_jax.sweep.report import collect, plot, write_report, write_summary


def run_grid(grid: str | Grid, out: str, *, tasks=None, seeds: int | None = None,
             frames: int | None = None, overrides: dict | None = None,
             max_runs_per_program: int = 64, devices=None, progress: bool = True,
             stop_after_programs: int | None = None, stop_after_chunks: int | None = None,
             time_limit_s: float | None = None, checkpoint_every_s: float = 0.0,
             select: tuple[int, ...] | None = None, json_lines: bool | None = None) -> dict:
    """Runs every missing run of `grid` into `out`; writes summary.csv, GRID.png, report.md
    of the runs finished so far. Every config is validated before anything compiles.
    `select`: only these indices of `plan`'s list (all the grid's programs, in a fixed
    order), in the order given; one process per program resumes a sweep alike.
    `stop_after_programs` / `stop_after_chunks` (per program) stop early as a kill would.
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
    every = plan(runs, mesh, max_runs_per_program, out, write=index == 0)
    chosen = check_select(select, len(every))
    programs = [p for p in (pending(every[k], out) for k in chosen) if p is not None]
    todo = [r for p in programs for r in p.runs]
    processes.check_same_todo([r.name for r in todo])
    processes.barrier("fac-sweep-todo")  # nobody writes a status before everyone has read them
    # sweep.json names the devices that ran the sweep: a call that runs nothing (outputs
    # only, or all finished) keeps the one there, so another machine can rewrite the outputs
    if index == 0 and (todo or not os.path.exists(os.path.join(out, "sweep.json"))):
        _write_plan(out, g, runs, count, mesh)
    as_json = json_output() if json_lines is None else json_lines
    if progress:
        plan_row = {"sweep": g.name, "runs": len(runs), "missing": len(todo),
                    "programs": len(programs), "devices": mesh.devices.size} | (
                        {"selected": list(chosen)} if select is not None else {}) | (
                        {"process": index, "processes": count} if count > 1 else {})
        print(json.dumps(plan_row) if as_json else format_sweep_plan(plan_row), flush=True)
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + time_limit_s
    n = len(programs) if stop_after_programs is None else stop_after_programs
    finished = _run_programs(programs[:n], len(programs), out, mesh, progress=progress,
                             deadline=deadline, stop_after_chunks=stop_after_chunks,
                             checkpoint_every_s=checkpoint_every_s, json_lines=as_json)
    processes.barrier("fac-sweep-done")
    # complete: this call's programs all ran; runs_missing: the grid's runs still to run
    outputs = {"programs_run": finished, "programs": len(programs),
               "complete": finished == len(programs), "wall_time_s": time.perf_counter() - t0,
               "runs_missing": sum(not is_done(out, r) for r in runs)}
    if index != 0:  # process 0 writes the sweep's outputs
        return outputs
    outputs |= _write_outputs(out, g, runs)
    if progress:
        print(json.dumps(outputs) if as_json else format_sweep_done(outputs), flush=True)
    return outputs


def _run_programs(programs, total: int, out, mesh, **kw) -> int:
    """Runs the programs in order (this process's share of each) until one stops early;
    lines name program k as k of `total` -> how many finished."""
    index, count = jax.process_index(), jax.process_count()
    finished = 0
    # a finished program's plots are drawn by one worker thread while the next program runs
    # (matplotlib takes ~1 s per run: device time otherwise idle); waited for below
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="fac-plots") as plots:
        # every process walks every program, so they stop alike
        for k, prog in enumerate(programs):
            mine = share(prog, index, count)
            if mine is not None and not run_program(
                    mine, out, mesh, label=program_label(mine, k, total), **kw):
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


def plan(runs: list[Run], mesh, max_runs_per_program: int, out: str | None = None,
         write: bool = False) -> list[Program]:
    """Every program of the grid's runs, finished or not, in a fixed order: an index names
    the same program in every later call on the same `--out` (`select`, `--program K`).
    Memory estimates are read from `out` and, with `write`, kept there (`memory_estimates`)."""
    count = jax.process_count()
    memory = memory_estimates(out, write)
    # max_runs is per process; each process takes its share of every program
    # programs no larger than the devices hold (estimated per structure, before any compile)
    return group(runs, max_runs_per_program * count, devices=mesh.devices.size * count,
                 runs_that_fit=lambda cfg: runs_that_fit(cfg, mesh, memory=memory) * count)


def pending(prog: Program, out: str) -> Program | None:
    """`prog` without its finished runs (the same program when none is finished, so its
    checkpoint resumes); None when all are finished."""
    left = tuple(r for r in prog.runs if not is_done(out, r))
    if len(left) == len(prog.runs):
        return prog
    return renamed(Program(prog.id, prog.method, left)) if left else None


def program_selection(text: str | None) -> tuple[int, ...] | None:
    """`--program K` -> (K,); `A:B` -> programs A..B-1; items joined by commas ("0:5,11,5:11")
    -> their programs in the order given."""
    if text is None:
        return None
    picked: list[int] = []
    for item in text.split(","):
        parts = item.split(":")
        try:
            start, stop = (int(parts[0]), int(parts[0]) + 1) if len(parts) == 1 else map(int, parts)
        except ValueError:
            raise ValueError(f"--program takes K, A:B (programs A..B-1) or a comma list of them, "
                             f"got {text!r}") from None
        if start < 0 or stop <= start:
            raise ValueError(f"--program takes K >= 0 or A:B with 0 <= A < B, got {item!r}")
        picked += range(start, stop)
    if len(set(picked)) < len(picked):
        raise ValueError(f"--program names a program twice: {text!r}")
    return tuple(picked)


def check_select(select: tuple[int, ...] | None, n: int) -> tuple[int, ...]:
    """The indices of the programs to run (all n without `select`); an index outside 0..n-1
    is a clear error."""
    if select is None:
        return tuple(range(n))
    bad = [k for k in select if not 0 <= k < n]
    if bad:
        raise ValueError(f"--program {bad[0]}: this sweep has {n} programs (indices 0.."
                         f"{n - 1}; `fac sweep ... --list-programs` lists them)")
    return tuple(select)


def list_programs(grid: str | Grid, out: str, *, tasks=None, seeds: int | None = None,
                  frames: int | None = None, overrides: dict | None = None,
                  max_runs_per_program: int = 64, devices=None) -> dict:
    """The grid's programs (`plan`'s order) and how many runs of each are missing in `out`;
    compiles nothing, writes nothing."""
    g = load_grid(grid) if isinstance(grid, str) else grid
    runs = expand(g, tasks, seeds, frames, overrides)
    check_run_dirs(out, runs)
    every = plan(runs, make_mesh(devices), max_runs_per_program, out)
    expected = expected_seconds(out, every)
    rows = []
    for i, p in enumerate(every):
        whole, done = expected.get((p.method, len(p.runs))), resumed_share(out, p)
        rows.append({"index": i, "id": p.id, "method": p.method, "runs": len(p.runs),
                     "missing": sum(not is_done(out, r) for r in p.runs), "expected_s": whole,
                     "done": round(done, 3),
                     "left_s": None if whole is None else round(whole * (1 - done), 1)})
    return {"sweep": g.name, "programs": len(rows),
            "missing": sum(1 for r in rows if r["missing"]), "list": rows}


def copy_finished_runs(grid: str | Grid, out: str, sources, *, tasks=None,
                       seeds: int | None = None, frames: int | None = None,
                       overrides: dict | None = None) -> dict:
    """Copies into out/runs each finished run of this sweep that a folder of `sources` (sweep
    folders, e.g. committed ones) holds: the run's own folder, with its status.json and a
    config.json equal to this sweep's run (another grid's run of the same name is left);
    a run in several folders: the first one's; a run folder already in `out` is kept.
    Nothing else is copied (the outputs are the sweep's own). -> {"copied": n, "from":
    {folder: n}}"""
    g = load_grid(grid) if isinstance(grid, str) else grid
    runs = expand(g, tasks, seeds, frames, overrides)
    missing = [s for s in sources if not os.path.isdir(os.path.join(s, "runs"))]
    if missing:
        raise FileNotFoundError(f"{missing[0]} holds no runs/ folder (not a sweep folder)")
    counts = {}
    for src in sources:
        n = 0
        for r in runs:
            have, dest = run_dir(src, r), run_dir(out, r)
            if os.path.exists(dest) or not is_done(src, r) or not run_files.same_config(
                    os.path.join(have, "config.json"), run_config_json(r)):
                continue
            shutil.copytree(have, dest)
            n += 1
        counts[src] = n
    return {"copied": sum(counts.values()), "from": counts}


def resumed_share(out: str, prog: Program) -> float:
    """The share of `prog`'s frames a resume starts from: with a checkpoint in `out`, the fewest
    frames its runs' metrics.csv reach over their budget (rows written after the checkpoint
    count too: a sweep checkpoints at its evaluations); 0 without one."""
    if all(is_done(out, r) for r in prog.runs):
        return 1.0
    if not os.path.exists(os.path.join(out, "programs", prog.id, "checkpoint.npz")):
        return 0.0
    reached = []
    for r in prog.runs:
        rows = run_files.read_rows(os.path.join(run_dir(out, r), "metrics.csv"))
        reached.append(rows[-1]["frames"] / r.cfg.frames if rows else 0.0)
    return min(1.0, min(reached))


def expected_seconds(out: str, programs: list[Program]) -> dict:
    """(method, runs per program) -> the median wall time of the finished programs of that
    method and size in `out` (their status.json); for a size none has finished, the largest
    such median of a smaller size of its method (more runs vmapped never take less time: a
    lower bound); sizes with neither are absent."""
    times: dict = {}
    for p in programs:
        if all(is_done(out, r) for r in p.runs):
            with open(os.path.join(run_dir(out, p.runs[0]), "status.json")) as f:
                wall = json.load(f).get("program_wall_time_s")
            if wall is not None:
                times.setdefault((p.method, len(p.runs)), []).append(wall)
    known = {k: round(statistics.median(v), 1) for k, v in times.items()}
    bounds = {}
    for key in {(p.method, len(p.runs)) for p in programs} - set(known):
        smaller = [t for (m, n), t in known.items() if m == key[0] and n < key[1]]
        if smaller:
            bounds[key] = max(smaller)
    return known | bounds


def _write_plan(out, g, runs, count, mesh) -> None:
    plan_ = {"grid": g.name, "tasks": sorted({r.task for r in runs}), "runs": len(runs),
             "processes": count, "devices": [str(d) for d in mesh.devices.flat]}
    run_files.replace_file(os.path.join(out, "sweep.json"),
                           lambda f: json.dump(plan_, f, indent=2))


def _write_outputs(out: str, g: Grid, runs: list[Run]) -> dict:
    """summary.csv, the figure and report.md of every run of the grid finished in `out`."""
    rows = collect(out, runs)
    tasks = list(dict.fromkeys(r.task for r in runs))
    variants = [v.name for v in g.variants]
    fig = plot(out, rows, g.name, tasks, variants)
    return {"summary": write_summary(out, rows), "figure": fig,
            "report": write_report(out, rows, g.name, g.description, tasks, variants, fig,
                                   len(runs))}
