"""FAC after success: does a run that solved its task stay solved? FAC with the clean expert
prior and with the `main` grid's corrupted prior on drawer-close, door-open and window-close,
evaluated every 5k frames; `python -m experiments.collapses SWEEP_DIR` counts the collapses
(a run that reached >= 0.9 evaluation success and later fell below 0.5).

    fac sweep experiments/grids/stability.py --out sweeps/stability
    python -m experiments.collapses sweeps/stability

The paper's sizes need a GPU for all 18 runs; on a CPU pass e.g. `--set agent.hidden_dim=256`.
"""

from fac_jax.sweep import Grid, Variant
from fac_jax.sweep.grids import MAIN_PRIOR

GRID = Grid(
    "stability",
    (Variant("FAC expert", overrides={"prior.policy": "expert"}),
     Variant("FAC main prior", overrides=MAIN_PRIOR)),
    tasks=("drawer-close", "door-open", "window-close"), seeds=3, frames=100_000,
    base={"eval_every_frames": 5000},
    description="FAC's evaluation success over a whole run (collapses after success)")
