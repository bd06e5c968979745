"""`fac` command line: `fac env-info`, `fac bench env`, `fac demo`."""

from __future__ import annotations

import argparse
import json
import sys


def _env_info(args) -> int:
    import jax

    import mjx_envs

    info = {"tasks": list(mjx_envs.TASKS), "jax": jax.__version__,
            "backend": jax.default_backend(), "devices": [str(d) for d in jax.devices()],
            "default_impl": mjx_envs.default_impl()}
    print(json.dumps(info))
    return 0


def _bench_env(args) -> int:
    from experiments.bench_env import bench_env

    for n in args.num_envs:  # one JSON line per batch size
        print(json.dumps(bench_env(args.task, n, impl=args.impl, obs=args.obs,
                                   steps=args.steps, action_repeat=args.action_repeat)),
              flush=True)
    return 0


def _demo(args) -> int:
    from experiments.demo import demo

    print(json.dumps(demo(args.task, args.num_envs, episodes=args.episodes)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fac", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("env-info", help="tasks, JAX backend and devices").set_defaults(fn=_env_info)
    bench = sub.add_parser("bench", help="benchmarks (print JSON lines)")
    bsub = bench.add_subparsers(dest="what", required=True)
    be = bsub.add_parser("env", help="vectorized env steps/s")
    be.add_argument("--task", default="drawer-open")
    be.add_argument("--num-envs", type=int, nargs="+", default=[32])
    be.add_argument("--impl", choices=("jax", "warp"), default=None)
    be.add_argument("--obs", choices=("state", "pixels"), default="state")
    be.add_argument("--steps", type=int, default=20, help="timed agent steps")
    be.add_argument("--action-repeat", type=int, default=1)
    be.set_defaults(fn=_bench_env)
    demo = sub.add_parser("demo", help="Meta-World's scripted policy on our envs")
    demo.add_argument("--task", default="drawer-close")
    demo.add_argument("--num-envs", type=int, default=4)
    demo.add_argument("--episodes", type=int, default=1)
    demo.set_defaults(fn=_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
