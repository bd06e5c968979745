"""Do the tasks' 84x84 pixel observations look the same on every physics backend?

For each task: `num_envs` random resets (the seed's keys), then `steps` env steps of the JAX
expert, rendered by Warp's batch renderer from the backend's poses. Writes the frames (the last
observation's newest RGB frame, uint8 [tasks, envs, 84, 84, 3]) to OUT/frames-IMPL.npz and a
montage PNG, and prints one JSON line per task; with --reference (an npz written by this script
on another backend or machine) each line also carries the mean absolute pixel difference and the
fraction of pixels that differ by more than 32 in some channel.

    python -m experiments.render_check --impl cpu --out results/mt10/render
    python -m experiments.render_check --impl warp --out DIR \\
        --reference results/mt10/render/frames-cpu.npz
"""

from __future__ import annotations

import argparse
import json
import os
import time

import jax
import numpy as np

import mjx_envs
from mjx_envs.pixels import RENDER_IMPLS
from priors.rollouts import rollout
from priors.specs import make_policy



def task_frames(task: str, impl: str, num_envs: int, steps: int, seed: int) -> np.ndarray:
    """uint8 [num_envs, 84, 84, 3]: the newest frame after `steps` expert steps."""
    env = mjx_envs.make_vec(task, num_envs, obs_type="pixels", impl=impl)
    prior = make_policy("expert", task)
    run = jax.jit(lambda key: rollout(env, prior, key, steps=steps).last.obs)
    obs = np.asarray(run(jax.random.key(seed)))
    return obs[..., -3:]  # channels-last stack of frames: the newest is last


def compare(frames: np.ndarray, reference: np.ndarray) -> dict:
    diff = np.abs(frames.astype(np.int16) - reference.astype(np.int16))
    return {"mean_abs_diff": round(float(diff.mean()), 3),
            "frac_pixels_off_32": round(float((diff.max(-1) > 32).mean()), 4)}


def montage(frames: np.ndarray) -> np.ndarray:
    """[tasks, envs, H, W, 3] -> one image, a row per task."""
    t, e, h, w, c = frames.shape
    return frames.transpose(0, 2, 1, 3, 4).reshape(t * h, e * w, c)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.MT10_EXTRA),
                   help="task names or sets (mt10, paper)")
    p.add_argument("--impl", choices=RENDER_IMPLS, default=None,
                   help="physics backend (default: mjx_envs.default_impl())")
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="folder for frames-IMPL.npz and the PNG")
    p.add_argument("--reference", default=None, help="frames npz to compare against")
    args = p.parse_args()
    tasks = mjx_envs.expand_tasks(args.tasks)
    impl = args.impl or mjx_envs.default_impl()
    ref = None
    if args.reference is not None:
        ref = np.load(args.reference)
        missing = [t for t in tasks if t not in ref.files]
        if missing:
            raise SystemExit(f"--reference {args.reference} has no frames of {missing}")
        sizes = {t: ref[t].shape[0] for t in tasks if ref[t].shape[0] != args.num_envs}
        if sizes:  # checked before anything compiles
            raise SystemExit(f"--reference {args.reference} holds {sizes} envs per task, not "
                             f"--num-envs {args.num_envs}")
    os.makedirs(args.out, exist_ok=True)
    frames = {}
    for task in tasks:
        t0 = time.perf_counter()
        frames[task] = task_frames(task, impl, args.num_envs, args.steps, args.seed)
        row = {"task": task, "impl": impl, "backend": jax.default_backend(),
               "num_envs": args.num_envs, "steps": args.steps, "seed": args.seed,
               "mean_pixel": round(float(frames[task].mean()), 2),
               "wall_s": round(time.perf_counter() - t0, 1)}
        if ref is not None:
            row |= compare(frames[task], ref[task])
        print(json.dumps(row), flush=True)
    np.savez_compressed(os.path.join(args.out, f"frames-{impl}.npz"), **frames)
    import imageio.v3 as iio

    iio.imwrite(os.path.join(args.out, f"frames-{impl}.png"),
                montage(np.stack([frames[t] for t in tasks])))


if __name__ == "__main__":
    main()
