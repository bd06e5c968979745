"""`fac` command line: `fac train`, `fac env-info`, `fac bench env`, `fac demo`.

`fac train [--preset P] [--out DIR] [--resume DIR] [config flags]`: the config flags are
generated from `fac_jax.config.TrainConfig` (e.g. --task, --obs, --frames, --num-envs, --seed,
--agent.lam, --prior.policy "expert+invert(0.2)"); `fac train --help` lists them all."""

from __future__ import annotations

import argparse
import json
import os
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
    sub.add_parser("train", help="train FAC or a baseline (fac train --help)")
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


def _train(argv: list[str]) -> int:
    import tyro

    from fac_jax import config as C
    from fac_jax import runner

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--preset", default="fac", choices=tuple(C.PRESETS))
    pre.add_argument("--out", default=None)
    pre.add_argument("--resume", default=None, metavar="DIR")
    pre.add_argument("--no-video", action="store_true")
    known, rest = pre.parse_known_args(argv)
    if known.resume:
        if rest:
            raise SystemExit(f"fac train --resume DIR takes the run's own config; got {rest}")
        with open(os.path.join(known.resume, "config.json")) as f:
            cfg = C.config_from_dict(json.load(f))
        out = known.resume
    else:
        cfg = tyro.cli(C.TrainConfig, default=C.preset(known.preset), args=rest,
                       prog="fac train", description="Train FAC (or a baseline preset: "
                       f"{', '.join(C.PRESETS)}; pass --preset NAME before other flags)")
        out = known.out or os.path.join("runs", f"{cfg.task}-{known.preset}-s{cfg.seed}")
    try:
        runner.train(cfg, out, resume=bool(known.resume), video=not known.no_video)
    except (ValueError, FileExistsError, FileNotFoundError) as e:
        print(f"fac train: error: {e}", file=sys.stderr)
        return 2
    print(json.dumps({"out": out}))
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "train":
        return _train(argv[1:])
    args = build_parser().parse_args(argv)
    return args.fn(args)


if __name__ == "__main__":
    sys.exit(main())
