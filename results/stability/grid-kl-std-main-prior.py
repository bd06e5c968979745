from fac_jax.sweep.grids import CORRUPTED_PRIOR, Grid, Variant as V
GRID = Grid("long-main-prior", (V("kl_std=actor", overrides=CORRUPTED_PRIOR),
                                V("kl_std=0.1", overrides=CORRUPTED_PRIOR | {"agent.kl_std": 0.1})),
            tasks=("drawer-close", "window-close"), seeds=2, frames=50_000,
            base={"agent.hidden_dim": 256, "eval_every_frames": 5000})
