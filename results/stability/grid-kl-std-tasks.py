from fac_jax.sweep.grids import Grid, Variant as V
GRID = Grid("long-tasks", (V("kl_std=actor"), V("kl_std=0.1", overrides={"agent.kl_std": 0.1})),
            tasks=("door-open", "window-close"), seeds=2, frames=50_000,
            base={"agent.hidden_dim": 256, "eval_every_frames": 5000})
