"""`fac` command line: `fac train`, `fac sweep`, `fac env-info`, `fac bench env`, `fac demo`.

A config field is set the same way in `fac train`, `fac sweep` and `fac bench train`: as a
flag generated from `fac_jax.config.TrainConfig` (`--agent.hidden-dim 256`, `--prior.policy
"expert+invert(0.2)"`; `fac train --help` lists them all) or as `--set agent.hidden_dim=256`
(the spelling of grid files). Two settings of one field that disagree are an error.
Arguments are parsed before JAX, MuJoCo or Warp are loaded; a config's values are checked
(`fac_jax.config.validate`, as `make_train` and a sweep's planning do first) before anything
is built or compiled."""

from __future__ import annotations

import argparse
import json
import os
import sys

from fac_jax import config as C
from fac_jax.progress import format_summary, json_output
from fac_jax.settings import FIELDS_HELP
from mjx_envs.names import DEFAULT_TASK


JSON_HELP = ("print JSON lines (each evaluation, the closing line), as when stdout is not a "
             "terminal; on one, the default is a short line per evaluation")


def _env_info(args) -> int:
    import jax

    import mjx_envs

    info = {"tasks": list(mjx_envs.TASKS), "jax": jax.__version__,
            "backend": jax.default_backend(), "devices": [str(d) for d in jax.devices()],
            "default_impl": mjx_envs.default_impl()}
    print(json.dumps(info))
    return 0


def _bench_env(args) -> int:
    from mjx_envs.names import check_choice

    check_choice(args.task, args.obs_type, args.impl)
    quiet_warp(args)
    from fac_jax.bench import bench_env

    for n in args.num_envs:  # one JSON line per batch size
        prof = args.profile and os.path.join(args.profile, f"{args.obs_type}-{n}")
        print(json.dumps(bench_env(args.task, n, impl=args.impl, obs_type=args.obs_type,
                                   steps=args.steps, action_repeat=args.action_repeat,
                                   profile=prof)), flush=True)
    return 0


def _bench_train(args) -> int:
    from fac_jax import methods as M
    from fac_jax.settings import overrides

    try:
        trains = [n for n, m in M.METHODS.items() if m.sweep == M.METHODS["fac"].sweep]
        if M.get(args.method).name not in trains:
            raise ValueError(f"--method {args.method}: fac bench train times the methods that "
                             f"train a TrainConfig ({', '.join(trains)})")
        base = M.train_config(args.method, args.preset)
        given = {"task": args.task, "obs_type": args.obs_type, "num_envs": args.num_envs,
                 "impl": args.impl}
        over = overrides(args.rest, args.set, base, "fac bench train")
        for path, value in given.items():
            if value is not None and path in over and over[path] != value:
                raise ValueError(f"--{path.replace('_', '-')} {value} and {path}={over[path]!r} "
                                 "(--set or a config flag) disagree; give one")
        bad = [n for n in [*args.runs, args.profile_runs, args.iterations] if n < 1]
        if bad:
            raise ValueError(f"--runs, --profile-runs and --iterations must be >= 1, got {bad[0]}")
        cfg = C.replace_paths(base, {k: v for k, v in given.items() if v is not None} | over)
        quiet_warp(args)
        from fac_jax.bench import bench_train, profile_train

        for r in args.runs:  # one JSON line per number of vmapped runs
            print(json.dumps(bench_train(cfg, runs=r, iterations=args.iterations)), flush=True)
        if args.profile:
            print(json.dumps(profile_train(cfg, args.iterations, args.profile,
                                           runs=args.profile_runs)), flush=True)
    except (ValueError, FileNotFoundError) as e:  # the config is checked before any compile
        print(f"fac bench train: error: {e}", file=sys.stderr)
        return 2
    return 0


def _demo(args) -> int:
    from mjx_envs.names import canonical_task

    canonical_task(args.task)
    quiet_warp(args)
    from fac_jax.demo import scripted_demo

    print(json.dumps(scripted_demo(args.task, args.num_envs, episodes=args.episodes)))
    return 0


def _sweep(args) -> int:
    from fac_jax import gpu_capture
    from fac_jax.settings import overrides
    from fac_jax.sweep import default_sweep_dir, load_grid
    from fac_jax.sweep.grids import check_fixed
    from mjx_envs.names import expand_tasks

    gpu_capture.apply()  # before JAX starts its GPU backend
    try:
        grid = load_grid(args.grid)
        expand_tasks(args.tasks or ())  # set names expand; unknown names fail here
        over = overrides(args.rest, args.set, C.TrainConfig(), "fac sweep")
        check_fixed(grid, args.frames, over)
        quiet_warp(args)
        from fac_jax.sweep import processes, run_grid
        from fac_jax.sweep.run import copy_finished_runs, list_programs, program_selection

        if args.program is not None and (args.outputs_only or args.copy_runs_from):
            flag = "--outputs-only" if args.outputs_only else "--copy-runs-from"
            raise ValueError(f"{flag} runs no program: drop --program")
        select = () if args.outputs_only else program_selection(args.program)
        out_dir = args.out or default_sweep_dir(args.grid)
        runs = dict(tasks=args.tasks, seeds=args.seeds, frames=args.frames, overrides=over)
        common = runs | dict(max_runs_per_program=args.max_runs_per_program)
        if args.copy_runs_from:
            print(json.dumps(copy_finished_runs(grid, out_dir, args.copy_runs_from, **runs)),
                  flush=True)
            return 0
        processes.initialize(args.coordinator, args.num_processes, args.process_id,
                             auto=args.distributed)
        if args.list_programs:
            print(json.dumps(list_programs(grid, out_dir, **common)), flush=True)
            return 0
        out = run_grid(grid, out_dir, **common, time_limit_s=args.time_limit,
                       checkpoint_every_s=args.checkpoint_every, select=select,
                       json_lines=json_output(args.json))
    except (ValueError, FileNotFoundError) as e:
        print(f"fac sweep: error: {e}", file=sys.stderr)
        return 2
    return 0 if out.get("complete", True) else 3


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fac", description=__doc__,
                                epilog="--verbose (anywhere): keep Warp's module-load lines")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("train", help="train FAC or a baseline (fac train --help)")
    sub.add_parser("env-info", help="tasks, JAX backend and devices").set_defaults(fn=_env_info)
    _add_sweep(sub)
    _add_bench(sub)
    _add_demo(sub)
    return p


def _add_sweep(sub) -> None:
    sw = sub.add_parser("sweep", help="a grid of runs (the paper's experiments), vmapped and "
                        "sharded over local devices; resumable")
    sw.add_argument("grid", help="built-in grid (main, prior-ablation, policy-noise, "
                    "success-noise, success-only) or a Python file defining GRID")
    sw.add_argument("--tasks", nargs="+", default=None, help="default: the grid's tasks; "
                    "set names expand: mt10 (Meta-World's MT10), paper (the paper's 8)")
    sw.add_argument("--seeds", type=int, default=None, help="seeds per variant (default 3)")
    sw.add_argument("--frames", type=int, default=None,
                    help="frames per run (default: the grid's, 100k); as --set frames=N")
    sw.add_argument("--out", default=None,
                    help="default: sweeps/NAME, the grid's name (a file's without .py)")
    sw.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE",
                    help="config overrides for every run, e.g. num_envs=32 "
                         "agent.hidden_dim=256; " + FIELDS_HELP + "; a grid's own setting "
                         "of a field cannot be overridden (an error)")
    sw.add_argument("--max-runs-per-program", type=int, default=64,
                    help="per process (each process takes its share of every program)")
    sw.add_argument("--time-limit", type=float, default=None, metavar="S",
                    help="stop, checkpointed, before an evaluation chunk that would end after "
                         "S seconds (exit 3; rerun to resume); one process only")
    sw.add_argument("--checkpoint-every", type=float, default=0.0, metavar="S",
                    help="least seconds between checkpoints (default 0: after every "
                         "evaluation chunk)")
    sw.add_argument("--json", action="store_true", help=JSON_HELP)
    sw.add_argument("--program", default=None, metavar="K|A:B[,...]",
                    help="run only program K (or A..B-1, or a comma list of these, in the "
                         "order given) of the programs --list-programs prints; finished runs "
                         "are skipped")
    one = sw.add_mutually_exclusive_group()  # each of these runs no program
    one.add_argument("--list-programs", action="store_true",
                     help="print the programs (index, id, runs, missing, expected_s: median "
                          "wall time of finished ones of its method and size or a smaller's, "
                          "done: share a checkpoint resumes from, left_s) as a JSON line, exit")
    one.add_argument("--copy-runs-from", nargs="+", default=None, metavar="FOLDER",
                     help="copy into --out each finished run of this sweep these sweep "
                          "folders hold (same run, same config.json; the first folder's "
                          "first), print how many as one JSON line and exit")
    one.add_argument("--outputs-only", action="store_true",
                     help="write summary.csv, the figure and report.md of the runs finished "
                          "so far and exit; runs and compiles nothing")
    mh = sw.add_argument_group("multi-process (jax.distributed; --out on a shared filesystem)")
    mh.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                    help="process 0's address, the same on every process")
    mh.add_argument("--num-processes", type=int, default=None)
    mh.add_argument("--process-id", type=int, default=None)
    mh.add_argument("--distributed", action="store_true",
                    help="read the three above from the cluster (SLURM, Open MPI, TPU)")
    sw.set_defaults(fn=_sweep)


def _add_bench(sub) -> None:
    from mjx_envs.names import IMPLS

    bench = sub.add_parser("bench", help="benchmarks (print JSON lines)")
    bsub = bench.add_subparsers(dest="what", required=True)
    be = bsub.add_parser("env", help="vectorized env steps/s", description="Env steps/s of "
                         "random actions. Defaults: TrainConfig's task; action repeat 1 (not "
                         "training's 2), so every env step is timed as it is counted")
    be.add_argument("--task", default=DEFAULT_TASK)
    be.add_argument("--num-envs", type=int, nargs="+", default=[32])
    be.add_argument("--impl", choices=IMPLS, default=None,
                    help="physics backend (default: mjx_envs.default_impl())")
    be.add_argument("--obs-type", choices=("state", "pixels"), default="state")
    be.add_argument("--steps", type=int, default=20, help="timed agent steps")
    be.add_argument("--action-repeat", type=int, default=1)
    be.add_argument("--profile", default=None, metavar="DIR",
                    help="also trace one rollout into DIR; print GPU time per kernel category")
    be.set_defaults(fn=_bench_env)
    bt = bsub.add_parser("train", help="end-to-end training frames/s, vmapped runs")
    bt.add_argument("--method", default="fac", help="fac, drqv2, drqv2-success, drqv2-warmup")
    bt.add_argument("--preset", default="fac", help="FAC's config preset")
    bt.add_argument("--task", default=None, help=f"default {DEFAULT_TASK}")
    bt.add_argument("--obs-type", choices=("state", "pixels"), default=None,
                    help=f"default: the method's ({C.TrainConfig.obs_type})")
    bt.add_argument("--num-envs", type=int, default=None,
                    help=f"default {C.TrainConfig.num_envs}")
    bt.add_argument("--impl", choices=IMPLS, default=None,
                    help="physics backend (default: mjx_envs.default_impl())")
    bt.add_argument("--runs", type=int, nargs="*", default=[1],
                    help="vmapped runs (seeds); none: only --profile")
    bt.add_argument("--iterations", type=int, default=50, help="timed iterations of all envs")
    bt.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE", help=FIELDS_HELP)
    bt.add_argument("--profile", default=None, metavar="DIR",
                    help="also trace --profile-runs vmapped runs (jax.profiler, into DIR) and "
                         "print GPU time per kernel category, and the cost per gradient update")
    bt.add_argument("--profile-runs", type=int, default=1, help="vmapped runs --profile traces")
    bt.set_defaults(fn=_bench_train)


def _add_demo(sub) -> None:
    demo = sub.add_parser("demo", help="Meta-World's scripted policy on our envs")
    demo.add_argument("--task", default=DEFAULT_TASK)
    demo.add_argument("--num-envs", type=int, default=4)
    demo.add_argument("--episodes", type=int, default=1)
    demo.set_defaults(fn=_demo)


def _train(argv: list[str], verbose: bool) -> int:
    from fac_jax import methods as M
    from fac_jax import settings as S

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--method", default="fac")
    pre.add_argument("--preset", default="fac", choices=tuple(C.PRESETS))
    pre.add_argument("--out", default=None)
    pre.add_argument("--resume", default=None, metavar="DIR")
    pre.add_argument("--no-video", action="store_true")
    pre.add_argument("--video-size", type=int, default=256,
                     help="pixels of each episode's tile in eval.mp4")
    pre.add_argument("--video-episodes", type=int, default=4)
    pre.add_argument("--wandb", action="store_true",
                     help="also log to Weights & Biases (pip install wandb; WANDB_MODE=offline "
                          "keeps it on this machine)")
    pre.add_argument("--wandb-project", default="fac-jax")
    pre.add_argument("--json", action="store_true", help=JSON_HELP)
    S.add_set_argument(pre)
    known, rest = pre.parse_known_args(argv)
    known.verbose = verbose
    try:
        method = M.get(known.method)
        if method.cli is None:
            runnable = ", ".join(n for n, m in M.METHODS.items() if m.cli)
            raise ValueError(f"method {method.name!r} runs in sweeps only (a grid's "
                             f"Variant(method={method.name!r})); fac train runs {runnable}")
        M.check_preset(method.name, known.preset)
    except ValueError as e:
        print(f"fac train: error: {e}", file=sys.stderr)
        return 2
    return M.entry(method.cli)(method, known, rest)


def train_run(method, known, rest: list[str]) -> int:
    """`fac train [--method NAME] [--preset NAME] [config flags]`: one run of a method that
    trains a TrainConfig (FAC, DrQ-v2), into its folder; resumable."""
    from fac_jax import methods as M
    from fac_jax import settings as S

    if known.resume and not os.path.isfile(os.path.join(known.resume, "config.json")):
        print(f"fac train: error: --resume {known.resume}: no run there (config.json missing)",
              file=sys.stderr)
        return 2
    try:
        if known.resume:
            if rest or known.set:
                raise ValueError(f"--resume DIR takes the run's own config; got "
                                 f"{rest + known.set}")
            with open(os.path.join(known.resume, "config.json")) as f:
                cfg = C.config_from_dict(json.load(f))
            out = known.resume
        else:
            base = M.train_config(method.name, known.preset)
            runnable = ", ".join(n for n, m in M.METHODS.items() if m.cli)
            cfg = S.settle(base, rest, known.set, "fac train", description=(
                f"Train a method (--method NAME: {runnable}; fac's config "
                f"presets: --preset {'|'.join(C.PRESETS)}; give both before other flags). "
                + FIELDS_HELP + "."))
            name = known.preset if method.name == "fac" else method.name
            out = known.out or os.path.join("runs", f"{cfg.task}-{name}-s{cfg.seed}")
        if not known.no_video and (known.video_size < 16 or known.video_episodes < 1):
            raise ValueError(f"--video-size must be >= 16 and --video-episodes >= 1, got "
                             f"{known.video_size}, {known.video_episodes}")
        if _uses_warp(cfg, video=not known.no_video):
            quiet_warp(known)
        from fac_jax import runner

        rows = runner.train_to_dir(cfg, out, resume=bool(known.resume),
                                   video=not known.no_video, video_size=known.video_size,
                                   video_episodes=known.video_episodes,
                                   json_lines=json_output(known.json), wandb=known.wandb,
                                   wandb_project=known.wandb_project)
    except (ValueError, FileExistsError, FileNotFoundError) as e:
        print(f"fac train: error: {e}", file=sys.stderr)
        return 2
    print_summary(runner.summary(rows, out), json_output(known.json))
    return 0


def print_summary(s: dict, as_json: bool) -> None:
    """One line at the end of a run: JSON, or `format_summary`'s sentence."""
    as_json = as_json or "final_success" not in s  # no evaluation: nothing to say in words
    print(json.dumps(s) if as_json else format_summary(s), flush=True)


def _uses_warp(cfg, video: bool) -> bool:
    """Whether a run loads Warp (its physics, its pixels or the video's renderer); a C-engine
    state run without video never does, and skips importing it (~1 s on a 2-core CPU)."""
    from mjx_envs.names import default_impl

    return video or cfg.obs_type == "pixels" or (cfg.impl or default_impl(cfg.obs_type)) == "warp"


def quiet_warp(args) -> None:
    """Warp prints a line per kernel module it loads (hundreds per run); `--verbose` keeps
    them. Called once a command's input is checked, as it loads Warp."""
    if getattr(args, "verbose", False):
        return
    try:
        import warp
    except ImportError:
        return
    warp.config.log_level = warp.LOG_WARNING
    _init_warp_muted_without_cuda(warp)


def _init_warp_muted_without_cuda(warp) -> None:
    """Where there is no CUDA driver, Warp's native init writes a "Warp CUDA warning" to stderr
    when it first runs (at the end of `fac train`, for the video) that tells a CPU user
    nothing; there Warp is initialized once now, with stderr muted."""
    from fac_jax.gpu_capture import has_cuda_driver

    if has_cuda_driver():
        return
    sys.stderr.flush()
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        warp.init()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    verbose = "--verbose" in argv
    if verbose:
        argv.remove("--verbose")
    if argv and argv[0] == "train":
        return _train(argv[1:], verbose)
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    takes_fields = args.command == "sweep" or getattr(args, "what", None) == "train"
    if rest and not takes_fields:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    args.rest, args.verbose = rest, verbose
    try:
        return args.fn(args)
    except (ValueError, FileNotFoundError) as e:  # bad input: one line, no traceback
        print(f"fac {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
