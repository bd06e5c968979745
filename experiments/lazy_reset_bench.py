"""Vmapped runs with env resets on every step beside resets taken lazily across runs
(`make_train(cfg, runs=R)`: one lax.cond over all runs, so resets, and with pixels the
final frames' render, run only on steps where an env of some run finished). Both compute the
same (tests/test_fac.py, tests/test_pixel_runs.py); this times them in one process,
alternating, with `fac_jax.bench`'s `bench_train` (or, `--env-only`, `bench_env`: the env
batch alone, random actions), one JSON line per timing:

    python experiments/lazy_reset_bench.py --runs 2 --iterations 63 --set agent.hidden_dim=256
    python experiments/lazy_reset_bench.py --obs-type pixels --runs 16 --iterations 20   # a GPU
    python experiments/lazy_reset_bench.py --env-only --obs-type pixels --runs 2 --iterations 63
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from fac_jax import config as C
from fac_jax.bench import bench_env, bench_train
from fac_jax.settings import FIELDS_HELP, add_set_argument, settle


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Config fields (16 envs per run unless set): " + FIELDS_HELP)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=63,
                    help="timed agent steps per call (63: one episode of the default task)")
    ap.add_argument("--repeats", type=int, default=2, help="alternating timings of each")
    add_set_argument(ap)
    ap.add_argument("--env-only", action="store_true",
                    help="time the env batch alone (16 envs per run, action repeat 2)")
    args, rest = ap.parse_known_args(argv)
    if args.runs < 2 or args.iterations < 1 or args.repeats < 1:
        ap.error("--runs must be >= 2, --iterations and --repeats >= 1")
    try:
        cfg = settle(dataclasses.replace(C.preset("fac"), num_envs=16), rest, args.set,
                     "python experiments/lazy_reset_bench.py")
        C.validate(cfg)  # --env-only reads the fields without make_train
    except ValueError as e:
        ap.error(str(e))
    for _ in range(args.repeats):
        for lazy in (False, True):
            if args.env_only:
                out = bench_env(cfg.task, cfg.num_envs, obs_type=cfg.obs_type,
                                steps=args.iterations,
                                action_repeat=cfg.action_repeat, runs=args.runs,
                                lazy_resets=lazy)
            else:
                out = bench_train(cfg, runs=args.runs, iterations=args.iterations,
                                  lazy_resets=lazy)
            print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
