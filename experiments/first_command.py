"""The README's first command, timed as a new user meets it: `fac train` run as a command
(imports, compile, training and evaluations included), once per seed, one after another;
for each seed the seconds from the command's start to each evaluation row and to the first
evaluation at >= 0.9 success.

    python -m experiments.first_command --seeds 3
    python -m experiments.first_command --seeds 3 --agent.init relu_gain   # any config field

Extra arguments go to `fac train` after the README's own (a config flag or `--set`). One JSON
line per seed, then a summary line.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time

README_COMMAND = ["train", "--task", "drawer-close", "--frames", "7500", "--eval-every-frames",
                  "2500", "--agent.hidden-dim", "256", "--warmup-prior-episodes", "16",
                  "--no-video"]


def time_seed(seed: int, extra: list[str], target: float) -> dict:
    """One `fac train` of the README's first command with `--seed seed` and `extra`."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "fac_jax.cli", *README_COMMAND, "--seed", str(seed),
               "--out", f"{out}/run", *extra]
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        rows, tail = [], []
        for line in p.stdout:
            tail = (tail + [line])[-20:]
            if line.startswith("{") and '"eval_success_rate"' in line:
                r = json.loads(line)
                if "frames" in r and "wall_time_s" in r:
                    rows.append([round(time.perf_counter() - t0, 1), int(r["frames"]),
                                 r["eval_success_rate"]])
        if p.wait() != 0:
            raise RuntimeError(f"fac train failed (seed {seed}):\n{''.join(tail)}")
    reached = [s for s, _, x in rows if x >= target]
    return {"seed": seed, "rows_s_frames_success": rows,
            "command_s": round(time.perf_counter() - t0, 1),
            "s_to_target": reached[0] if reached else None}


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeds 1..N, one after another")
    ap.add_argument("--target", type=float, default=0.9, help="evaluation success to time")
    args, extra = ap.parse_known_args(argv)
    if args.seeds < 1:
        ap.error("--seeds must be >= 1")
    out = []
    for seed in range(1, args.seeds + 1):
        out.append(time_seed(seed, extra, args.target))
        print(json.dumps(out[-1]), flush=True)
    times = [r["s_to_target"] for r in out]
    print(json.dumps({"command": "fac " + " ".join(README_COMMAND + extra), "target": args.target,
                      "seeds_reaching_target": sum(t is not None for t in times),
                      "s_to_target": times}), flush=True)
    return out


if __name__ == "__main__":
    main()
