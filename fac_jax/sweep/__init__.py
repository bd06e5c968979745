"""`fac sweep`: the paper's experiments as one command.

    from fac_jax.sweep import run_grid
    run_grid("policy-noise", "sweeps/pn", tasks=["drawer-close"], seeds=3)

Runs already finished in `out` are skipped, so a killed sweep restarted with the same
arguments finishes only the missing runs (a program stopped mid-way resumes from its
checkpoint). Several processes (`jax.distributed`, see `fac_jax.sweep.processes`) split every
program between them.
"""

from __future__ import annotations

import importlib

from fac_jax.sweep.grids import BUILTIN, Grid, Variant, default_sweep_dir, load_grid

# Loaded on first use: `fac sweep` finds a grid (and reports a bad one) before loading JAX.
_LAZY = {"run_grid": "fac_jax.sweep.run", "Program": "fac_jax.sweep.programs",
         "Run": "fac_jax.sweep.programs", "expand": "fac_jax.sweep.programs",
         "group": "fac_jax.sweep.programs"}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'fac_jax.sweep' has no attribute {name!r}")


__all__ = ["BUILTIN", "Grid", "Program", "Run", "Variant", "default_sweep_dir", "expand", "group",
           "load_grid", "run_grid"]
