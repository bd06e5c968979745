"""Same seed, same run? One compiled training program run twice from the same initial state
(one seed), every per-iteration metric and every parameter compared; and the env batch alone
(random actions from one key) rolled out twice, so a difference can be put on the physics and
renderer or on the update. One JSON line per check:

    python experiments/determinism.py --obs-type state pixels --iterations 300
    XLA_FLAGS=--xla_gpu_deterministic_ops=true python experiments/determinism.py ...

`identical` is bitwise equality; otherwise `max_abs_diff` and `first_diverging_iteration` per
metric that differs, and the largest relative difference over the parameters. Run once with
XLA's deterministic ops and once without (experiments/gpu/bench.sh `determinism` does both)
to tell XLA's non-deterministic kernels (atomics in scatters and reductions) from Warp's.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os

import jax
import jax.numpy as jnp
import numpy as np

import mjx_envs
from fac_jax import config as C
from fac_jax.settings import add_set_argument, settle
from fac_jax.train import make_train


def compare(a, b) -> dict:
    """Per-leaf comparison of two pytrees of [iterations, ...] metrics."""
    out = {}
    for k in a:
        x, y = np.asarray(a[k], np.float64), np.asarray(b[k], np.float64)
        if np.array_equal(x, y, equal_nan=True):
            continue
        d = np.abs(x - y).reshape(x.shape[0], -1).max(axis=1)
        out[k] = {"max_abs_diff": float(np.nanmax(d)),
                  "first_diverging_iteration": int(np.argmax(d > 0))}
    return out


def params_rel_diff(a, b) -> float:
    num = sum(float(jnp.sum(jnp.square(x - y))) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))
    den = sum(float(jnp.sum(jnp.square(x))) for x in jax.tree.leaves(a))
    return (num / max(den, 1e-30)) ** 0.5


def train_twice(cfg: C.TrainConfig, iterations: int) -> dict:
    init, iterate, _ = make_train(cfg)
    ts0 = jax.jit(init)(jax.random.key(cfg.seed))
    step = jax.jit(lambda ts: iterate(ts, iterations)).lower(ts0).compile()
    (ts_a, m_a), (ts_b, m_b) = step(ts0), step(ts0)
    m_a, m_b = jax.device_get((m_a, m_b))
    diff = compare(m_a, m_b)
    return {"check": "train", "obs_type": cfg.obs_type, "iterations": iterations,
            "updated_iterations": int(np.sum(m_a["updated"])), "identical": not diff
            and params_rel_diff(ts_a.agent, ts_b.agent) == 0.0, "metrics_differing": diff,
            "params_rel_diff": params_rel_diff(ts_a.agent, ts_b.agent)}


def env_twice(cfg: C.TrainConfig, steps: int) -> dict:
    env = mjx_envs.make_vec(cfg.task, cfg.num_envs, obs_type=cfg.obs_type, impl=cfg.impl,
                            action_repeat=cfg.action_repeat)

    def rollout(key):
        def body(s, k):
            a = jax.random.uniform(k, (cfg.num_envs, mjx_envs.ACTION_SIZE), minval=-1, maxval=1)
            s = env.step(s, a)
            return s, {"obs": s.obs.astype(jnp.float32), "reward": s.reward}
        k0, k1 = jax.random.split(key)
        return jax.lax.scan(body, env.reset(k0), jax.random.split(k1, steps))[1]

    f = jax.jit(rollout).lower(jax.random.key(0)).compile()
    a, b = jax.device_get((f(jax.random.key(0)), f(jax.random.key(0))))
    diff = compare(a, b)
    return {"check": "env", "obs_type": cfg.obs_type, "steps": steps, "identical": not diff,
            "differing": diff}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--obs-type", nargs="+", choices=("state", "pixels"),
                    default=["state", "pixels"])
    ap.add_argument("--iterations", type=int, default=300, help="agent steps of all envs")
    add_set_argument(ap)
    args, rest = ap.parse_known_args(argv)
    if args.iterations < 1:
        ap.error("--iterations must be >= 1")
    base = C.TrainConfig(num_envs=16, seed_frames=1000)  # other fields: flags or --set
    try:
        cfgs = [settle(dataclasses.replace(base, obs_type=o), rest, args.set,
                       "python experiments/determinism.py") for o in args.obs_type]
        for cfg in cfgs:  # env_twice builds its envs without make_train
            C.validate(cfg)
    except ValueError as e:
        ap.error(str(e))
    common = {"backend": jax.default_backend(), "device": str(jax.devices()[0].device_kind),
              "xla_flags": os.environ.get("XLA_FLAGS", "")}
    for cfg in cfgs:
        for out in (env_twice(cfg, args.iterations), train_twice(cfg, args.iterations)):
            print(json.dumps(common | out), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
