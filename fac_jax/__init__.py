"""FAC (Foundation-guided Actor-Critic) on a DrQ-v2 backbone, in JAX: the product.

    from fac_jax import TrainConfig, make_train, preset

- `config`: frozen dataclasses with the paper's defaults; `resolve` checks a config once and
  builds its backend choice and priors.
- `train`: `make_train` -> `Trainer(init, run, evaluate)`, pure and vmappable, in named
  stages (act, reward, store, learn); `agent`, `networks`, `losses`, `buffers`, `warmup`.
- `loop` (the one host loop), `run_files` (config.json, metrics.csv, checkpoints),
  `runner` (`fac train`), `sweep/` (`fac sweep`), `bench` (`fac bench`), `demo`,
  `brax_train` (Brax's PPO/SAC), `progress`, `video`, `cli`.
"""

from fac_jax.config import AgentConfig, PriorConfig, TrainConfig, preset, resolve
from fac_jax.train import Trainer, TrainState, make_train

__all__ = ["AgentConfig", "PriorConfig", "TrainConfig", "preset", "resolve", "make_train",
           "Trainer", "TrainState"]
