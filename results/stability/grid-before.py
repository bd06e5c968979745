from fac_jax.sweep.grids import Grid, Variant as V
GRID = Grid("repro", (V("FAC expert", overrides={"prior.policy": "expert"}),),
            tasks=("drawer-close",), seeds=3, frames=45_000,
            base={"agent.hidden_dim": 256, "eval_every_frames": 5000})
