"""Collapses after success in a sweep folder: per task and variant, the runs that reached
`--high` (default 0.9) evaluation success and later fell below `--low` (0.5), with each run's
best, final and last-5 mean success, its peak Q and its final share of saturated actions.

    python -m experiments.collapses SWEEP_DIR [--high 0.9] [--low 0.5] [--json]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys


def collapsed(success: list[float], high: float, low: float) -> bool:
    """True when the curve reaches `high` and later drops below `low`."""
    reached = False
    for s in success:
        if reached and s < low:
            return True
        reached = reached or s >= high
    return False


def run_stats(rows: list[dict], high: float, low: float) -> dict:
    ok = [r for r in rows if r.get("eval_success_rate", "") != ""]
    s = [float(r["eval_success_rate"]) for r in ok]

    def num(k):
        v = [float(r[k]) for r in ok if r.get(k, "") not in ("", "nan")]
        return [x for x in v if math.isfinite(x)]

    q = num("q_max")
    sat = num("actor_saturated")
    return {"frames": int(float(ok[-1]["frames"])) if ok else 0, "best": max(s, default=0.0),
            "final": s[-1] if s else 0.0, "last5": sum(s[-5:]) / max(len(s[-5:]), 1),
            "collapsed": collapsed(s, high, low), "q_max": max(q) if q else None,
            "saturated_final": sat[-1] if sat else None}


def table(sweep_dir: str, high: float = 0.9, low: float = 0.5) -> list[dict]:
    """One row per (task, variant): runs, collapses, mean best / final / last-5 success."""
    summary = os.path.join(sweep_dir, "summary.csv")
    if not os.path.exists(summary):
        raise FileNotFoundError(f"{summary} missing: not a finished `fac sweep` folder")
    by_run: dict[tuple, list[dict]] = {}
    with open(summary) as f:
        for r in csv.DictReader(f):
            by_run.setdefault((r["task"], r["variant"], r["seed"]), []).append(r)
    groups: dict[tuple, list[dict]] = {}
    for (task, variant, _), rows in by_run.items():
        rows.sort(key=lambda r: float(r["frames"]))
        groups.setdefault((task, variant), []).append(run_stats(rows, high, low))
    out = []
    for (task, variant), stats in groups.items():
        n = len(stats)
        mean = lambda k: round(sum(x[k] for x in stats) / n, 3)  # noqa: E731
        out.append({"task": task, "variant": variant, "runs": n,
                    "collapses": sum(x["collapsed"] for x in stats),
                    "best": mean("best"), "final": mean("final"), "last5": mean("last5"),
                    "frames": min(x["frames"] for x in stats)})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_dir")
    p.add_argument("--high", type=float, default=0.9)
    p.add_argument("--low", type=float, default=0.5)
    p.add_argument("--json", action="store_true", help="JSON lines instead of a table")
    a = p.parse_args(argv)
    if not 0 <= a.low <= a.high <= 1:
        p.error("need 0 <= --low <= --high <= 1")
    rows = table(a.sweep_dir, a.high, a.low)
    if a.json:
        for r in rows:
            print(json.dumps(r))
        return 0
    print("| task | variant | runs | collapses | best | final | mean of last 5 evals | frames |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['task']} | {r['variant']} | {r['runs']} | {r['collapses']} | {r['best']:.2f} "
              f"| {r['final']:.2f} | {r['last5']:.2f} | {r['frames']:,} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
