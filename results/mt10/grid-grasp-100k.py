from fac_jax.sweep.grids import Grid, Variant as V
GRID = Grid("grasp-100k", (V("FAC expert, kl_std 0.1",
                             overrides={"prior.policy": "expert", "agent.kl_std": 0.1}),),
            tasks=("push", "pick-place", "peg-insert-side"), seeds=2, frames=100_000,
            base={"agent.hidden_dim": 256, "eval_every_frames": 10_000})
