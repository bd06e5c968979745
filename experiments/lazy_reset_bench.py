"""Vmapped training runs with env resets on every step beside resets taken lazily across runs
(`make_train(..., vmap_axis=...)`: one lax.cond over all runs, so resets, and with pixels the
final frames' render, run only on steps where an env of some run finished). Both compute the
same (tests/test_fac.py); this times them in one process, alternating, and prints one JSON
line per timing:

    python experiments/lazy_reset_bench.py --runs 2 --iterations 20            # state, CPU
    python experiments/lazy_reset_bench.py --obs pixels --runs 16 --iterations 20   # a GPU
    python experiments/lazy_reset_bench.py --env-only --obs pixels --runs 2 --iterations 63
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import jax

from fac_jax import config as C
from fac_jax.train import RUNS_AXIS, make_train


def timed(res: C.Resolved, runs: int, iterations: int, axis: str | None) -> dict:
    init, run, _ = make_train(res, num_runs=runs, vmapped=True, vmap_axis=axis)
    vmap = lambda f: jax.vmap(f, axis_name=axis)  # noqa: E731
    ts = jax.jit(vmap(init))(jax.random.split(jax.random.key(0), runs))
    t0 = time.perf_counter()
    step = jax.jit(vmap(lambda t: run(t, iterations))).lower(ts).compile()
    compile_s = time.perf_counter() - t0
    ts, _ = step(ts)  # warm (replay fills, caches)
    t0 = time.perf_counter()
    ts, m = step(ts)
    jax.block_until_ready(m)
    wall = time.perf_counter() - t0
    frames = runs * iterations * res.cfg.num_envs * res.cfg.action_repeat
    return {"resets": "lazy across runs" if axis else "every step", "runs": runs,
            "obs": res.cfg.obs, "frames_per_s": frames / wall, "s_per_iteration": wall / iterations,
            "episodes_done": int(m["episodes_done"].sum()), "compile_s": compile_s,
            "device": str(jax.devices()[0].device_kind)}


def timed_env(task: str, obs: str, runs: int, num_envs: int, steps: int, axis: str | None,
              impl: str | None) -> dict:
    """The VecEnv alone, vmapped over `runs` copies, `steps` agent steps of random actions."""
    import mjx_envs

    v = mjx_envs.make_vec(task, num_envs, obs=obs, impl=impl, num_runs=runs,
                          max_worlds=num_envs * runs, lazy_reset=axis is not None,
                          vmap_axis=axis)
    acts = jax.random.uniform(jax.random.key(1), (steps, runs, num_envs, 4), minval=-1,
                              maxval=1)

    def one(key, a):
        def body(s, x):
            s = v.step(s, x)
            return s, s.done.sum()
        return jax.lax.scan(body, v.reset(key), a)[1].sum()

    keys = jax.random.split(jax.random.key(0), runs)
    fn = jax.jit(jax.vmap(one, axis_name=axis, in_axes=(0, 1))).lower(keys, acts).compile()
    jax.block_until_ready(fn(keys, acts))
    t0 = time.perf_counter()
    done = jax.block_until_ready(fn(keys, acts))
    wall = time.perf_counter() - t0
    return {"resets": "lazy across runs" if axis else "every step", "runs": runs, "obs": obs,
            "what": "env", "num_envs": num_envs, "env_steps_per_s": runs * num_envs * steps / wall,
            "episodes_done": int(done.sum()), "device": str(jax.devices()[0].device_kind)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="drawer-close")
    ap.add_argument("--obs", choices=("state", "pixels"), default="state")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=20, help="timed iterations per call")
    ap.add_argument("--repeats", type=int, default=2, help="alternating timings of each")
    ap.add_argument("--set", nargs="*", default=[], metavar="PATH=VALUE")
    ap.add_argument("--env-only", action="store_true",
                    help="time the VecEnv alone (16 envs per copy, --iterations agent steps)")
    args = ap.parse_args(argv)
    if args.runs < 2 or args.iterations < 1 or args.repeats < 1:
        ap.error("--runs must be >= 2, --iterations and --repeats >= 1")
    if args.env_only:
        for _ in range(args.repeats):
            for axis in (None, RUNS_AXIS):
                print(json.dumps(timed_env(args.task, args.obs, args.runs, 16, args.iterations,
                                           axis, None)), flush=True)
        return 0
    cfg = C.replace_paths(C.preset("fac"), {"task": args.task, "obs": args.obs, "num_envs": 16,
                                            **C.parse_sets(args.set)})
    C.validate(cfg)
    res = C.resolve(dataclasses.replace(cfg, seed_frames=0))
    for _ in range(args.repeats):
        for axis in (None, RUNS_AXIS):
            print(json.dumps(timed(res, args.runs, args.iterations, axis)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
