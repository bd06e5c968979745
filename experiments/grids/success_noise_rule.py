"""The noisy success prior under each success-buffer rule: `noisy(0.017, 0.099)` flips the
ground-truth flag independently at every step, so under the default rule (`any_step`: an
episode enters when M_R flags any of its steps) most failed episodes enter the buffer
(1 - 0.983^62 = 65% of a 62-step episode's), under `final_step` only the 1.7% whose last step
is flipped. The success-noise grid's paper-like FAC (`weak` policy, state VIP value) with
that prior under each rule, 3 seeds, 100k frames, drawer-open (where it ends at 0.00 under
either rule: docs/results.md, "The policy-noise, success-only and success-noise grids").

    fac sweep experiments/grids/success_noise_rule.py --out sweeps/success-noise-rule
"""

from fac_jax.sweep import Grid, Variant
from fac_jax.sweep.grids import MAIN_PRIOR, MAIN_VALUE

NOISY = MAIN_PRIOR | {"prior.success": "noisy(0.017,0.099)"}

GRID = Grid(
    "success-noise-rule",
    tuple(Variant(f"noisy 1.7%/9.9%, success buffer: {rule.replace('_', ' ')}",
                  overrides=NOISY | {"agent.success_buffer_rule": rule}, by_obs=MAIN_VALUE)
          for rule in ("any_step", "final_step")),
    tasks=("drawer-open",), seeds=3, frames=100_000,
    description="the noisy success prior under each success-buffer rule")
