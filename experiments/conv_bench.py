"""The pixel encoder's gradient inside a training loop: `fac_jax.conv`'s forms side by side.

Times `--steps` steps of an SGD loop (`lax.scan`, as training runs its updates) on the DrQ-v2
encoder, each step one value-and-gradient of a random linear read-out of the features of
`--batch` images (plus, with `--rest N`, N more images through the encoder without gradient,
as the update's next and success-buffer observations), with each of `--forms`: `default`
(`fac_jax.conv.conv_general_dilated`), `lax` (autodiff of `lax.conv_general_dilated`) and
`agent.encoder_conv`'s names (`make_conv(gpu=...)`: on the CPU the GPU forms are the default),
side by side in one process, alternating, on the default backend. The gradients agree with
the first form's to float rounding (`max_rel_diff`).

    python experiments/conv_bench.py [--batch 32 256] [--steps 4] [--repeats 3]
    python experiments/conv_bench.py --batch 256 --rest 512 --forms autodiff s2d patches

Prints one JSON line per batch size.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # fac_jax


def _loop(conv, batch: int, rest: int, steps: int, dtype: str):
    import jax
    import jax.numpy as jnp

    from fac_jax.networks import Encoder

    enc = Encoder(dtype, conv=conv)
    k = jax.random.split(jax.random.key(0), 3)
    obs = jax.random.randint(k[0], (steps, batch + rest, 84, 84, 9), 0, 256).astype(jnp.uint8)
    params = enc.init(k[1], obs[0, :1])
    readout = jax.random.normal(k[2], (32 * 35 * 35,)) / 100.0

    def loss(p, x):
        out = jnp.mean(enc.apply(p, x[:batch]) @ readout)
        if rest:
            out += jnp.mean(jax.lax.stop_gradient(enc.apply(p, x[batch:])) @ readout)
        return out

    def run(p):
        def step(p, x):
            val, g = jax.value_and_grad(loss)(p, x)
            return jax.tree.map(lambda a, b: a - 1e-3 * b, p, g), (val, g)
        return jax.lax.scan(step, p, obs)

    return jax.jit(run), params


def measure(batch: int, rest: int, steps: int, repeats: int, dtype: str, forms) -> dict:
    import jax
    import jax.numpy as jnp
    from jax import lax

    from fac_jax.conv import conv_general_dilated, make_conv

    impls = {f: {"default": conv_general_dilated, "lax": lax.conv_general_dilated}.get(f)
             or make_conv(f) for f in forms}
    fns = {n: _loop(c, batch, rest, steps, dtype) for n, c in impls.items()}
    out = {n: jax.block_until_ready(f(p)) for n, (f, p) in fns.items()}  # compile, warm up
    times = {n: [] for n in fns}
    for _ in range(repeats):
        for n, (f, p) in fns.items():
            t0 = time.perf_counter()
            jax.block_until_ready(f(p))
            times[n].append(time.perf_counter() - t0)
    med = {n: sorted(t)[len(t) // 2] / steps for n, t in times.items()}
    first = forms[0]

    def rel(n):
        return max(float(jnp.abs(a - b).max() / (jnp.abs(b).max() + 1e-12)) for a, b in
                   zip(jax.tree.leaves(out[n][1][1]), jax.tree.leaves(out[first][1][1])))

    return {"bench": "encoder value_and_grad in lax.scan", "batch": batch, "rest": rest,
            "steps": steps, "encoder_dtype": dtype, "s_per_step": med,
            "speedup_vs_" + first: {n: med[first] / med[n] for n in forms},
            "max_rel_diff": {n: rel(n) for n in forms},
            "backend": jax.default_backend(), "device": str(jax.devices()[0].device_kind),
            "jax": jax.__version__}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--batch", type=int, nargs="+", default=[32, 256])
    p.add_argument("--steps", type=int, default=4, help="loop steps per timing")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--rest", type=int, default=0, help="images per step without gradient")
    p.add_argument("--encoder-dtype", default="float32", choices=("float32", "bfloat16"))
    p.add_argument("--forms", nargs="+", default=["default", "lax"],
                   help="default, lax, or agent.encoder_conv names (fac_jax.config.ENCODER_CONVS); the first is the "
                        "reference of speedup and max_rel_diff")
    args = p.parse_args(argv)
    from fac_jax.config import ENCODER_CONVS
    bad = [f for f in args.forms if f not in ("default", "lax", *ENCODER_CONVS)]
    if bad:
        p.error(f"unknown --forms {bad}: known default, lax, {', '.join(ENCODER_CONVS)}")
    if min(args.batch) < 1 or args.steps < 1 or args.repeats < 1 or args.rest < 0:
        p.error("--batch, --steps and --repeats must be >= 1, --rest >= 0")
    for b in args.batch:
        print(json.dumps(measure(b, args.rest, args.steps, args.repeats, args.encoder_dtype,
                                 args.forms)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
