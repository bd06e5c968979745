"""Which episodes enter the success buffer: those M_R flagged at any step (the paper's "successful
trajectories identified by M_R", the default `agent.success_buffer_rule=any_step`) against those
judged successful at their last step (`final_step`), with the corrupted expert
`expert+discretize+uniform(0.5)` as the policy prior, on button-press-topdown (the press
succeeds, the button springs back, so an episode that succeeded often does not end in success)
and drawer-close, 3 seeds.

    fac sweep experiments/grids/success_rule.py --out sweeps/success_rule
"""

from fac_jax.sweep import Grid, Variant
from fac_jax.sweep.grids import CORRUPTED_PRIOR

GRID = Grid(
    "success_rule",
    tuple(Variant(f"FAC, success buffer: {rule.replace('_', ' ')}",
                  overrides=CORRUPTED_PRIOR | {"agent.success_buffer_rule": rule})
          for rule in ("any_step", "final_step")),
    tasks=("button-press-topdown", "drawer-close"), seeds=3, frames=100_000,
    base={"eval_every_frames": 5000},
    description="the success buffer's rule: any step flagged by M_R, or the last step")
