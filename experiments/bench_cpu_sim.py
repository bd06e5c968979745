"""Which C-engine batching the `impl="cpu"` backend uses: `mujoco.batch.Batch.step` against
`mujoco.rollout` (plus the per-env kinematics the task code then needs) for one env step
(5 substeps) of N envs of a task's model, from the same contact-settled state. Prints JSON.

    python -m experiments.bench_cpu_sim --task drawer-open --num-envs 16 --threads 2
"""

from __future__ import annotations

import argparse
import json
import time

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np

import mjx_envs
from mjx_envs.base import N_SUBSTEPS


def bench(task: str, n: int, threads: int, steps: int = 300) -> dict:
    m = mjx_envs.make(task, impl="cpu").mj_model
    b = mujoco.batch.Batch(m, n, nthread=threads)
    b.reset()
    for _ in range(20):
        b.step(nstep=N_SUBSTEPS)
    rows = b.state.copy()
    t = time.perf_counter()
    for _ in range(steps):
        b.state[:] = rows
        b.step(nstep=N_SUBSTEPS)
        np.array(b.bind("xpos"))
    t_batch = (time.perf_counter() - t) / steps
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    init = np.empty((n, mujoco.mj_stateSize(m, spec)))
    for i in range(n):
        mujoco.mj_setState(m, d, rows[i], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_getState(m, d, init[i], spec)
    ctrl = np.zeros((n, N_SUBSTEPS, m.nu))
    datas = [mujoco.MjData(m) for _ in range(threads)]
    with mujoco.rollout.Rollout(nthread=threads) as r:
        r.rollout([m] * n, datas, init, ctrl, nstep=N_SUBSTEPS)
        t = time.perf_counter()
        for _ in range(steps):
            state, _ = r.rollout([m] * n, datas, init, ctrl, nstep=N_SUBSTEPS)
            for i in range(n):  # the poses the task code reads
                mujoco.mj_setState(m, d, state[i, -1], spec)
                mujoco.mj_kinematics(m, d)
        t_roll = (time.perf_counter() - t) / steps
    return {"task": task, "num_envs": n, "threads": threads,
            "batch_step_env_steps_per_s": n / t_batch,
            "rollout_env_steps_per_s": n / t_roll, "batch_over_rollout": t_roll / t_batch}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="drawer-open")
    p.add_argument("--num-envs", type=int, nargs="+", default=[16, 64])
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args(argv)
    for n in a.num_envs:
        print(json.dumps(bench(a.task, n, a.threads)), flush=True)


if __name__ == "__main__":
    main()
