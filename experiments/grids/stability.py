"""FAC after success: does a run that solved its task stay solved? FAC with the clean expert prior
and with the corrupted `expert+discretize+uniform(0.5)`, each with sigma-hat (the std of L_reg's
and L_succ's Gaussians) the actor's own std or fixed at 0.1, without and with LayerNorm in every
MLP layer (`agent.layernorm_mlp`, the paper's real-robot setting), on drawer-close, door-open
and window-close, 3 seeds, evaluated every 5k frames; `python -m experiments.collapses
SWEEP_DIR` counts the collapses (a run that reached >= 0.9 evaluation success and later fell
below 0.5).

    fac sweep experiments/grids/stability.py --out sweeps/stability
    python -m experiments.collapses sweeps/stability

The paper's sizes need a GPU for all 72 runs; on a CPU pass e.g. `--set agent.hidden_dim=256`.
"""

from fac_jax.sweep import Grid, Variant
from fac_jax.sweep.grids import CORRUPTED_PRIOR

# sigma-hat: the actor's own std (the default) against a fixed 0.1 (agent.kl_std, a vmapped
# hyper-parameter); LayerNorm changes the networks, so it makes programs of its own
KL = {"actor std": {}, "kl_std 0.1": {"agent.kl_std": 0.1}}
LN = {"": {"agent.layernorm_mlp": False}, ", LayerNorm": {"agent.layernorm_mlp": True}}
PRIORS = {"expert": {"prior.policy": "expert"}, "main prior": CORRUPTED_PRIOR}
GRID = Grid(
    "stability",
    tuple(Variant(f"FAC {p}, {k}{n}", overrides=o | kl | ln) for n, ln in LN.items()
          for k, kl in KL.items() for p, o in PRIORS.items()),
    tasks=("drawer-close", "door-open", "window-close"), seeds=3, frames=100_000,
    base={"eval_every_frames": 5000},
    description="FAC's evaluation success over a whole run (collapses after success)")
