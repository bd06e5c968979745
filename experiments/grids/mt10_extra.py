"""FAC on MT10's five tasks beyond the paper's eight (window-open, reach, push, pick-place,
peg-insert-side), state obs, with the clean expert prior and with the corrupted expert
`expert+discretize+uniform(0.5)` (the grid predates `weak`), at a budget
that fits a 2-core CPU (hidden 256, 30k frames, 2 seeds):

    fac sweep experiments/grids/mt10_extra.py --out sweeps/mt10-extra
    fac sweep experiments/grids/mt10_extra.py --out sweeps/mt10-extra --set frames=100000 \\
        agent.hidden_dim=1024        # the paper's budget and sizes (a GPU)
"""

from fac_jax.sweep import Grid, Variant
from mjx_envs.names import MT10_EXTRA
from fac_jax.sweep.grids import CORRUPTED_PRIOR


GRID = Grid(
    "mt10-new-tasks",
    (Variant("FAC expert", overrides={"prior.policy": "expert"}),
     Variant("FAC main prior", overrides=CORRUPTED_PRIOR)),
    tasks=MT10_EXTRA, seeds=2, frames=30_000,
    base={"agent.hidden_dim": 256, "eval_every_frames": 5000},
    description="FAC on the five MT10 tasks the paper does not use")
