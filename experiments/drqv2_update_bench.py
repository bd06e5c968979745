"""Gradient updates/s of the official DrQ-v2 update beside fac-jax's `--method drqv2` update.

The official one is `DrQV2Agent.update` of facebookresearch/drqv2's `drqv2.py` (PyTorch), run
from a local copy of that repository (`--drqv2-dir`, holding `drqv2.py` and `utils.py`; it is
not shipped with fac-jax: `git clone https://github.com/facebookresearch/drqv2`). Both run
the paper's Meta-World sizes (obs 9x84x84 uint8, action 4, batch 256, feature 50, hidden 1024,
DrQ-v2's random shift) on batches already on the GPU, rotated among `--batches` sets so the
timing is not of one cached batch. Ours runs as one jitted `lax.scan` of updates, for 1 run
and vmapped over `--runs` runs (each its own agent and batches); updates/s counts every run's.

    python experiments/drqv2_update_bench.py --drqv2-dir ~/src/drqv2 [--runs 1 16] [--updates 200]

Prints one JSON line per measurement (median of `--repeats` timings). The official agent runs
with `torch.backends.cudnn.benchmark = True`, as its `train.py` sets. Ours also reports XLA's
FLOP count of one update (`flops_per_update`, of the traced program before fusion) and the
FLOP rate it implies. The official file's commit is `DRQV2_COMMIT`, else a `COMMIT` file in
`--drqv2-dir`, else `git rev-parse HEAD` where that folder is a checkout of its own.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import types

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # fac_jax

from mjx_envs.names import ACTION_SIZE  # noqa: E402  (light: no JAX, no MuJoCo)

OBS = (84, 84, 9)  # NHWC for ours; the official agent takes (9, 84, 84)
ACTION, BATCH = ACTION_SIZE, 256  # the tasks' action size


def _median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2]


def official(drqv2_dir: str, updates: int, batches: int, repeats: int,
             device: str = "cuda") -> dict:
    """The official agent's `update(replay_iter, step)` on `device` tensors, `updates` per
    timing."""
    import torch

    for name in ("hydra", "omegaconf"):  # imported by drqv2.py / utils.py, unused by update
        if name not in sys.modules:
            try:
                __import__(name)
            except ImportError:
                mod = types.ModuleType(name)
                mod.OmegaConf = None
                sys.modules[name] = mod
    sys.path.insert(0, drqv2_dir)
    import drqv2  # noqa: E402

    torch.backends.cudnn.benchmark = True  # as drqv2's train.py
    dev = torch.device(device)
    sync = torch.cuda.synchronize if dev.type == "cuda" else (lambda: None)
    agent = drqv2.DrQV2Agent(obs_shape=(OBS[2], OBS[0], OBS[1]), action_shape=(ACTION,),
                             device=dev, lr=1e-4, feature_dim=50, hidden_dim=1024,
                             critic_target_tau=0.01, num_expl_steps=2000, update_every_steps=2,
                             stddev_schedule="linear(1.0,0.1,500000)", stddev_clip=0.3,
                             use_tb=False)
    g = torch.Generator(device=dev).manual_seed(0)

    def batch():
        obs = lambda: torch.randint(0, 256, (BATCH, OBS[2], OBS[0], OBS[1]), device=dev,  # noqa: E731
                                    dtype=torch.uint8, generator=g)
        return (obs(), torch.rand(BATCH, ACTION, device=dev, generator=g) * 2 - 1,
                torch.rand(BATCH, 1, device=dev, generator=g),
                torch.full((BATCH, 1), 0.99 ** 3, device=dev), obs())

    data = [batch() for _ in range(batches)]

    def loop():
        while True:
            yield from data

    it = loop()
    for i in range(20):  # warm-up: cuDNN algorithm choice, allocator
        agent.update(it, 2 * i)
    sync()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(updates):
            agent.update(it, 2 * i)  # even steps: update_every_steps=2 updates on each
        sync()
        times.append(time.perf_counter() - t0)
    t = _median(times)
    return {"impl": "official-drqv2", "runs": 1, "updates_per_s": updates / t,
            "s_per_update": t / updates, "torch": torch.__version__,
            "cudnn_benchmark": torch.backends.cudnn.benchmark,
            "cudnn_allow_tf32": torch.backends.cudnn.allow_tf32,
            "matmul_allow_tf32": torch.backends.cuda.matmul.allow_tf32,
            "device": torch.cuda.get_device_name(0) if dev.type == "cuda" else "cpu",
            "drqv2_commit": _commit(drqv2_dir)}


def ours(runs: int, updates: int, batches: int, repeats: int, encoder_dtype: str,
         encoder_conv: str = "autodiff") -> dict:
    """`fac_jax.agent.update` of the `drqv2` method on pixels, `updates` per timing, one jitted
    scan; vmapped over `runs` runs when runs > 1."""
    import dataclasses

    import jax
    import jax.numpy as jnp

    from fac_jax.methods import train_config
    from fac_jax.agent import HParams, Networks, update

    cfg = dataclasses.replace(train_config("drqv2"), obs_type="pixels")
    a = dataclasses.replace(cfg.agent, encoder_dtype=encoder_dtype, encoder_conv=encoder_conv)
    nets = Networks(a, pixels=True, action_dim=ACTION, vmapped_runs=runs > 1)
    hp = HParams.from_config(a)

    def make_data(key):
        ks = jax.random.split(key, 5)
        n = (batches, BATCH)
        obs = lambda k: jax.random.randint(k, n + OBS, 0, 256, jnp.int32).astype(jnp.uint8)  # noqa: E731
        batch = {"obs": obs(ks[0]), "next_obs": obs(ks[1]),
                 "action": jax.random.uniform(ks[2], n + (ACTION,), minval=-1, maxval=1),
                 "prior_action": jnp.zeros(n + (ACTION,)),
                 "return": jax.random.uniform(ks[3], n), "discount": jnp.full(n, 0.99 ** 3),
                 "valid": jnp.ones(n)}
        succ = {"obs": jnp.zeros((batches, 1) + OBS, jnp.uint8),
                "action": jnp.zeros(n + (ACTION,)), "valid": jnp.zeros(n)}
        return batch, succ

    def init(key):
        return nets.init(key, jnp.zeros(OBS, jnp.uint8), hp), make_data(jax.random.fold_in(key, 1))

    def many(agent, data, key):
        def body(ag, i):
            pick = lambda x: jax.lax.dynamic_index_in_dim(x, i % batches, keepdims=False)  # noqa: E731
            batch, succ = jax.tree.map(pick, data)
            ag, m = update(nets, ag, hp, batch, succ, jax.random.fold_in(key, i), 0.5, 0.0)
            return ag, m["critic_loss"]
        return jax.lax.scan(body, agent, jnp.arange(updates))

    keys = jax.random.split(jax.random.key(0), runs)
    if runs > 1:
        agent, data = jax.jit(jax.vmap(init))(keys)
        step = jax.jit(jax.vmap(many))
    else:
        agent, data = jax.jit(init)(keys[0])
        step, keys = jax.jit(many), keys[0]
    t0 = time.perf_counter()
    compiled = step.lower(agent, data, keys).compile()
    compile_s = time.perf_counter() - t0
    agent, loss = compiled(agent, data, keys)  # warm-up
    jax.block_until_ready(loss)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        agent, loss = compiled(agent, data, keys)
        jax.block_until_ready(loss)
        times.append(time.perf_counter() - t0)
    t = _median(times)

    def one(agent, data, key):  # one update, for XLA's FLOP count
        batch, succ = jax.tree.map(lambda x: x[0], data)
        return update(nets, agent, hp, batch, succ, key, 0.5, 0.0)[0]

    one = jax.jit(jax.vmap(one) if runs > 1 else one)
    flops = _flops(one.lower(agent, data, keys))
    flops = flops / runs if flops else None
    return {"impl": "fac-jax", "runs": runs, "encoder_dtype": encoder_dtype,
            "encoder_conv": encoder_conv,
            "updates_per_s": runs * updates / t, "s_per_update": t / (runs * updates),
            "flops_per_update": flops,
            "tflop_per_s": flops * runs * updates / t / 1e12 if flops else None,
            "compile_s": compile_s, "finite": bool(jnp.isfinite(loss).all()),
            "jax": jax.__version__, "device": str(jax.devices()[0].device_kind)}


def _flops(lowered) -> float | None:
    """XLA's FLOP count of a lowered program (None where the backend gives none)."""
    ca = lowered.cost_analysis()
    ca = ca[0] if isinstance(ca, (list, tuple)) and ca else ca
    return float(ca["flops"]) if isinstance(ca, dict) and ca.get("flops") else None


def _commit(path: str) -> str | None:
    """The official file's commit: DRQV2_COMMIT, a COMMIT file beside it, or the HEAD of `path`
    where `path` is a git checkout's top (not a folder inside another repository)."""
    if os.environ.get("DRQV2_COMMIT"):
        return os.environ["DRQV2_COMMIT"]
    marker = os.path.join(path, "COMMIT")
    if os.path.isfile(marker):
        return open(marker).read().strip() or None
    try:
        git = lambda *a: subprocess.run(["git", "-C", path, *a], capture_output=True,  # noqa: E731
                                        text=True, check=True).stdout.strip()
        top = git("rev-parse", "--show-toplevel")
        return git("rev-parse", "HEAD") if os.path.samefile(top, path) else None
    except (OSError, subprocess.CalledProcessError):
        return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--drqv2-dir", default=None,
                   help="a copy of facebookresearch/drqv2 (drqv2.py, utils.py); none: ours only")
    p.add_argument("--runs", type=int, nargs="+", default=[1, 16])
    p.add_argument("--updates", type=int, default=200, help="updates per timing")
    p.add_argument("--batches", type=int, default=4, help="distinct batches rotated per run")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--official-only", action="store_true")
    p.add_argument("--torch-device", default="cuda", help="the official agent's device")
    p.add_argument("--encoder-dtype", nargs="+", default=["float32"],
                   choices=("float32", "bfloat16"))
    from fac_jax.config import ENCODER_CONVS
    p.add_argument("--encoder-conv", nargs="+", default=["autodiff"], choices=ENCODER_CONVS,
                   help="agent.encoder_conv forms, each timed (the GPU's convolution forms)")
    args = p.parse_args(argv)
    if args.drqv2_dir and not os.path.isfile(os.path.join(args.drqv2_dir, "drqv2.py")):
        p.error(f"--drqv2-dir {args.drqv2_dir}: no drqv2.py there")
    if min(args.runs) < 1 or args.updates < 1 or args.batches < 1 or args.repeats < 1:
        p.error("--runs, --updates, --batches and --repeats must be >= 1")
    rows = []
    if args.drqv2_dir:
        rows.append(official(args.drqv2_dir, args.updates, args.batches, args.repeats,
                             args.torch_device))
        print(json.dumps(rows[-1]), flush=True)
    if args.official_only:
        return 0
    for dtype in args.encoder_dtype:
        for r in args.runs:
            for form in args.encoder_conv:
                rows.append(ours(r, args.updates, args.batches, args.repeats, dtype, form))
                if rows[0]["impl"] == "official-drqv2":
                    rows[-1]["ratio_to_official"] = (rows[-1]["updates_per_s"]
                                                     / rows[0]["updates_per_s"])
                print(json.dumps(rows[-1]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
