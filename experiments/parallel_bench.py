"""Programs side by side on one GPU: P processes, each timing `fac bench train`'s iterations of
R vmapped runs, all starting their timed call at the same moment; the card's total frames/s
and runs of 100k frames per hour with P sharing it, beside fewer processes, in one call (the
sweep's `PARALLEL=P`, experiments/gpu/sweep.sh, measured on the training loop alone). One JSON
line per P; with P = 1 among them, each line has its ratio to one process alone.

    python experiments/parallel_bench.py --processes 1 4 --runs 1 --iterations 100 \\
        --set obs_type=pixels

Each process is allowed 0.9/P of the GPU's memory, taken as needed (as sweep.sh gives it). The
total counts every process's frames over the window from the first timed start to the last
timed end, so a process that finishes early does not inflate it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def aggregate(results: list[dict]) -> dict:
    """One line from the processes' `bench_train` results (their timed frames, start and end,
    seconds since the epoch): total frames over the shared window, and whether every timed
    call overlapped every other."""
    starts = [r["timed_start_unix"] for r in results]
    ends = [r["timed_end_unix"] for r in results]
    start, end = min(starts), max(ends)
    frames = sum(r["timed_frames"] for r in results)
    overlap = max(starts) < min(ends)
    fps = frames / (end - start)
    return {"processes": len(results), "frames_per_s_total": fps,
            "frames_per_s_each": [r["frames_per_s"] for r in results],
            "runs_of_100k_frames_per_hour": 3600 * fps / 100_000, "window_s": end - start,
            "windows_overlap": overlap}


def _worker(folder: str, index: int, args) -> None:
    """Compiles and warms one bench program, says so (folder/ready-INDEX), waits for
    folder/go, times one call, writes folder/result-INDEX.json."""
    from fac_jax import bench
    from fac_jax import config as C
    from fac_jax.settings import settle

    cfg = settle(C.TrainConfig(task=args.task), [], args.set, "parallel_bench")
    C.validate(cfg)

    def wait():
        open(os.path.join(folder, f"ready-{index}"), "w").close()
        while not os.path.exists(os.path.join(folder, "go")):
            time.sleep(0.01)

    out = bench.bench_train(cfg, runs=args.runs, iterations=args.iterations, before_timing=wait)
    with open(os.path.join(folder, f"result-{index}.json"), "w") as f:
        json.dump(out, f)


def side_by_side(p: int, args, timeout_s: float) -> dict:
    """P workers started together; their results aggregated (an error names the worker)."""
    folder = tempfile.mkdtemp(prefix="parallel-bench-")
    env = os.environ | {"XLA_PYTHON_CLIENT_PREALLOCATE": "false",
                        "XLA_PYTHON_CLIENT_MEM_FRACTION": f"{0.9 / p:.3f}"}
    cmd = [sys.executable, os.path.abspath(__file__), "--task", args.task, "--runs",
           str(args.runs), "--iterations", str(args.iterations), "--set", *args.set]
    procs = [subprocess.Popen(cmd + ["--worker", folder, str(i)], env=env) for i in range(p)]
    deadline = time.time() + timeout_s
    while sum(os.path.exists(os.path.join(folder, f"ready-{i}")) for i in range(p)) < p:
        dead = [i for i, q in enumerate(procs) if q.poll() not in (None, 0)]
        if dead or time.time() > deadline:
            for q in procs:
                q.kill()
            raise RuntimeError(f"parallel_bench: worker {dead or 'timeout'} of {p} did not "
                               "get to its timed call")
        time.sleep(0.05)
    open(os.path.join(folder, "go"), "w").close()
    for i, q in enumerate(procs):
        if q.wait(timeout=max(deadline - time.time(), 1)) != 0:
            raise RuntimeError(f"parallel_bench: worker {i} of {p} exited {q.returncode}")
    results = []
    for i in range(p):
        with open(os.path.join(folder, f"result-{i}.json")) as f:
            results.append(json.load(f))
    first = results[0]
    return aggregate(results) | {k: first[k] for k in (
        "task", "obs_type", "num_envs", "runs", "hidden_dim", "encoder_dtype", "encoder_conv",
        "timed_iterations", "device", "backend")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--processes", type=int, nargs="+", default=[1, 4])
    ap.add_argument("--task", default="drawer-close")
    ap.add_argument("--runs", type=int, default=1, help="vmapped runs in each process")
    ap.add_argument("--iterations", type=int, default=100, help="timed iterations")
    ap.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE",
                    help="config overrides, as `fac bench train --set`")
    ap.add_argument("--timeout", type=float, default=600, help="seconds per P")
    ap.add_argument("--worker", nargs=2, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        _worker(args.worker[0], int(args.worker[1]), args)
        return 0
    if min(args.processes) < 1 or args.runs < 1 or args.iterations < 1:
        print("parallel_bench: error: --processes, --runs and --iterations take counts >= 1",
              file=sys.stderr)
        return 2
    try:  # bad config input: one line, before any worker compiles
        from fac_jax import config as C
        from fac_jax.settings import settle

        C.validate(settle(C.TrainConfig(task=args.task), [], args.set, "parallel_bench"))
    except ValueError as e:
        print(f"parallel_bench: error: {e}", file=sys.stderr)
        return 2
    alone = None
    for p in args.processes:
        line = side_by_side(p, args, args.timeout)
        if p == 1:
            alone = line["frames_per_s_total"]
        if alone:
            line["total_vs_one_process"] = line["frames_per_s_total"] / alone
        print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
