"""Vmapped runs with env resets on every step beside resets taken lazily across runs
(`make_train(..., vmap_axis=...)`: one lax.cond over all runs, so resets, and with pixels the
final frames' render, run only on steps where an env of some run finished). Both compute the
same (tests/test_fac.py, tests/test_pixel_runs.py); this times them in one process,
alternating, with `fac_jax.bench`'s `bench_train` (or, `--env-only`, `bench_env`: the env
batch alone, random actions), one JSON line per timing:

    python experiments/lazy_reset_bench.py --runs 2 --iterations 63 --set agent.hidden_dim=256
    python experiments/lazy_reset_bench.py --obs pixels --runs 16 --iterations 20   # a GPU
    python experiments/lazy_reset_bench.py --env-only --obs pixels --runs 2 --iterations 63
"""

from __future__ import annotations

import argparse
import json

from fac_jax import config as C
from fac_jax.bench import bench_env, bench_train


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="drawer-close")
    ap.add_argument("--obs", choices=("state", "pixels"), default="state")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=63,
                    help="timed agent steps per call (63: one episode of the default task)")
    ap.add_argument("--repeats", type=int, default=2, help="alternating timings of each")
    ap.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE",
                    help="training config fields (num_envs 16 unless set)")
    ap.add_argument("--env-only", action="store_true",
                    help="time the env batch alone (16 envs per run, action repeat 2)")
    args = ap.parse_args(argv)
    if args.runs < 2 or args.iterations < 1 or args.repeats < 1:
        ap.error("--runs must be >= 2, --iterations and --repeats >= 1")
    cfg = C.replace_paths(C.preset("fac"), {"task": args.task, "obs": args.obs, "num_envs": 16,
                                            **C.parse_sets(args.set)})
    C.validate(cfg)
    for _ in range(args.repeats):
        for lazy in (False, True):
            if args.env_only:
                out = bench_env(args.task, cfg.num_envs, obs=args.obs, steps=args.iterations,
                                action_repeat=cfg.action_repeat, runs=args.runs,
                                lazy_resets=lazy)
            else:
                out = bench_train(cfg, runs=args.runs, iterations=args.iterations,
                                  lazy_resets=lazy)
            print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
