"""The pixel encoder's gradient inside a training loop: `fac_jax.conv` against autodiff's.

Times `--steps` steps of an SGD loop (`lax.scan`, as training runs its updates) on the DrQ-v2
encoder, each step one value-and-gradient of a random linear read-out of the features, with
the encoder's convolution gradient from `fac_jax.conv` (the default) and from autodiff of
`lax.conv_general_dilated`, side by side in one process, alternating, on the default
backend. The two gradients agree to float rounding (`max_rel_diff`).

    python experiments/cpu_conv_bench.py [--batch 32 256] [--steps 4] [--repeats 3]

Prints one JSON line per batch size.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # fac_jax


def _loop(conv, batch: int, steps: int, dtype: str):
    import jax
    import jax.numpy as jnp

    from fac_jax.networks import Encoder

    enc = Encoder(dtype, conv=conv)
    k = jax.random.split(jax.random.key(0), 3)
    obs = jax.random.randint(k[0], (steps, batch, 84, 84, 9), 0, 256).astype(jnp.uint8)
    params = enc.init(k[1], obs[0, :1])
    readout = jax.random.normal(k[2], (32 * 35 * 35,)) / 100.0

    def loss(p, x):
        return jnp.mean(enc.apply(p, x) @ readout)

    def run(p):
        def step(p, x):
            val, g = jax.value_and_grad(loss)(p, x)
            return jax.tree.map(lambda a, b: a - 1e-3 * b, p, g), (val, g)
        return jax.lax.scan(step, p, obs)

    return jax.jit(run), params


def measure(batch: int, steps: int, repeats: int, dtype: str) -> dict:
    import jax
    import jax.numpy as jnp
    from jax import lax

    from fac_jax.conv import conv_general_dilated

    impls = {"fac_jax.conv": conv_general_dilated, "autodiff": lax.conv_general_dilated}
    fns = {n: _loop(c, batch, steps, dtype) for n, c in impls.items()}
    out = {n: jax.block_until_ready(f(p)) for n, (f, p) in fns.items()}  # compile, warm up
    times = {n: [] for n in fns}
    for _ in range(repeats):
        for n, (f, p) in fns.items():
            t0 = time.perf_counter()
            jax.block_until_ready(f(p))
            times[n].append(time.perf_counter() - t0)
    med = {n: sorted(t)[len(t) // 2] / steps for n, t in times.items()}
    ga, gb = out["fac_jax.conv"][1][1], out["autodiff"][1][1]
    rel = max(float(jnp.abs(a - b).max() / (jnp.abs(b).max() + 1e-12))
              for a, b in zip(jax.tree.leaves(ga), jax.tree.leaves(gb)))
    return {"bench": "encoder value_and_grad in lax.scan", "batch": batch, "steps": steps,
            "encoder_dtype": dtype, "s_per_step": med,
            "speedup": med["autodiff"] / med["fac_jax.conv"], "max_rel_diff": rel,
            "backend": jax.default_backend(), "device": str(jax.devices()[0].device_kind),
            "jax": jax.__version__}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--batch", type=int, nargs="+", default=[32, 256])
    p.add_argument("--steps", type=int, default=4, help="loop steps per timing")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--encoder-dtype", default="float32", choices=("float32", "bfloat16"))
    args = p.parse_args(argv)
    if min(args.batch) < 1 or args.steps < 1 or args.repeats < 1:
        p.error("--batch, --steps and --repeats must be >= 1")
    for b in args.batch:
        print(json.dumps(measure(b, args.steps, args.repeats, args.encoder_dtype)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
