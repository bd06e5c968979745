"""Training the `distilled` policy prior (its network and loading: `priors.learned`): a small
task-conditioned network trained by behaviour cloning on
rollouts of a noisy prior, standing in for the paper's diffusion-distilled prior (App. C.2:
conditioned on an 8-way one-hot task embedding; AdamW, lr 5e-4, weight decay 1e-4, cosine
schedule, gradient norm 1, batch 256). It reads the 39-float state.

    python -m priors.distilled --tasks drawer-open drawer-close --out distilled.msgpack
    priors.make_policy("distilled:distilled.msgpack")
"""

from __future__ import annotations

import argparse

import jax.numpy as jnp
import numpy as np

import mjx_envs

from priors.fitting import check_trainable, collect, fit
from priors.learned import DistilledNet, embedded_tasks, save_params

DEFAULT_SOURCE = "expert+uniform(0.5)"


def fit_policy(states, actions, task_ids, *, epochs: int = 300, batch: int = 256,
               lr: float = 5e-4, seed: int = 0):
    """Behaviour cloning (MSE on the mean action)."""
    return fit(DistilledNet(), lambda out, y: jnp.mean(jnp.square(out - y)),
               (states, task_ids, actions), epochs=epochs, batch=batch, lr=lr, seed=seed)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description="Train the distilled policy prior by BC.")
    p.add_argument("--tasks", nargs="+", default=list(embedded_tasks()))
    p.add_argument("--source", default=DEFAULT_SOURCE, help="prior whose rollouts are cloned")
    p.add_argument("--episodes", type=int, default=50, help="rollouts per task")
    p.add_argument("--epochs", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    check_trainable(a.tasks)
    xs, ys, ts = [], [], []
    for t in a.tasks:
        x, y, _ = collect(t, a.source, a.episodes, a.seed)
        xs.append(x), ys.append(y), ts.append(np.full(len(x), mjx_envs.task_id(t), np.int32))
    params, loss = fit_policy(np.concatenate(xs), np.concatenate(ys), np.concatenate(ts),
                         epochs=a.epochs, seed=a.seed)
    save_params(a.out, params, {"out": a.out, "tasks": a.tasks, "source": a.source,
                                "episodes": a.episodes, "epochs": a.epochs, "seed": a.seed,
                                "samples": int(sum(len(x) for x in xs)), "final_bc_loss": loss})


if __name__ == "__main__":
    main()
