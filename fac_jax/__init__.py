"""FAC (Foundation-guided Actor-Critic) on a DrQ-v2 backbone, in JAX: the product.

    from fac_jax import TrainConfig, make_train, preset

- `config`: frozen dataclasses (defaults: the paper's where it gives one, else DrQ-v2's or
  ours: docs/design.md, "Where each default comes from"); `resolve` checks a config and
  builds its priors, as `make_train` does first.
- `methods`: the registry of what runs (FAC, DrQ-v2, BC, the prior alone, Brax's PPO/SAC),
  looked up by name in `fac train --method`, grids and `fac sweep`.
- `train`: `make_train` -> `Trainer(init, iterate, evaluate)`, pure and vmappable, in named
  stages (act, reward, store, learn); `agent`, `networks`, `losses`, `buffers`, `warmup`.
- `loop` (the one host loop), `run_files` (config.json, metrics.csv, checkpoints),
  `runner` (`fac train`), `sweep/` (`fac sweep`), `bench` (`fac bench`), `demo`,
  `brax_train` (Brax's PPO/SAC), `progress`, `video`, `cli`.
"""

import importlib

from fac_jax.config import AgentConfig, PriorConfig, TrainConfig, preset, resolve

# Loaded on first use, so that `fac --help` and input errors do not wait for JAX and MuJoCo.
_LAZY = {"make_train": "fac_jax.train", "Trainer": "fac_jax.train",
         "TrainState": "fac_jax.train"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fac_jax' has no attribute {name!r}")


__all__ = ["AgentConfig", "PriorConfig", "TrainConfig", "preset", "resolve", "make_train",
           "Trainer", "TrainState"]
