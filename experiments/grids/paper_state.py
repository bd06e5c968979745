"""The paper's prior-quality figures in one sweep: `policy-noise` (Fig. 8b), `success-noise`
(Fig. 8c) and `success-only` (Fig. 13), with the one clean-prior FAC run that all three compare
against run once. Every FAC variant writes its priors in one batched form (the policy prior as
`expert+discretize(d)+uniform(u)+invert(i)`, the success prior as `noisy(fp,fn)`), so per task
8 variants share one compiled program; the learned success classifier and DrQ-v2 on the
success reward are a program each. Per task: 3 programs of 24, 3 and 3 runs at 3 seeds, where
the three grids alone make 2 + 2 + 2 programs (5 of them of 3 runs), and the clean-prior
baseline runs once, not three times.

    fac sweep experiments/grids/paper_state.py --out sweeps/paper-state
    TIME_LIMIT=560 bash experiments/gpu/sweep.sh DIR experiments/grids/paper_state.py

Random streams differ from the built-in grids' (the corruption chain splits its keys
differently), so a run here equals its built-in twin in distribution, not number for number.
"""

from fac_jax.sweep import Grid, Variant
from fac_jax.sweep.grids import LEARNED_SUCCESS, POLICY_NOISE, policy_prior

CLEAN_POLICY = {"prior.policy": policy_prior()}
GROUND_TRUTH = {"prior.success": "noisy(0,0)"}  # as ground_truth, in the noisy form

GRID = Grid(
    "paper-state",
    (*(Variant(f"policy: {v.name}", overrides=v.overrides | GROUND_TRUTH)
       for v in POLICY_NOISE),  # "policy: clean" is the baseline of all three figures
     Variant("success: noisy 1.7%/9.9%",
             overrides=CLEAN_POLICY | {"prior.success": "noisy(0.017,0.099)"}),
     Variant("success: none", overrides=CLEAN_POLICY | {"prior.success": "noisy(0,1)"}),
     Variant("success: learned",
             overrides=CLEAN_POLICY | {"prior.success": LEARNED_SUCCESS}),
     Variant("DrQ-v2 on the success reward", method="drqv2-success")),
    description="Figs. 5b, 5c and 6 in one sweep: FAC with corrupted policy priors, with "
                "success priors of the paper's error rates, our learned classifier or none, "
                "and DrQ-v2 on the 0/1 success reward")
