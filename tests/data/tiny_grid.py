"""A GRID file for tests: toy sizes, one program of three seed-paired variants (two identical,
one with lr=NaN that must diverge alone) and one of a different prior, whose two variants differ
only in the corruption rate (a prior param: one program; invert(0) must equal clean)."""

from fac_jax.sweep import Grid, Variant

TINY = {"num_envs": 2, "seed_frames": 8, "replay_size": 400, "eval_episodes": 2,
        "success_buffer_episodes": 4, "eval_every_frames": 24, "agent.batch_size": 8,
        "agent.hidden_dim": 32, "agent.feature_dim": 8}

GRID = Grid("tiny", (
    Variant("clean"),
    Variant("clean copy"),
    Variant("nan lr", overrides={"agent.lr": float("nan")}),
    Variant("invert(0)", overrides={"prior.policy": "expert+invert(0)"}),
    Variant("invert(0.5)", overrides={"prior.policy": "expert+invert(0.5)"}),
), tasks=("drawer-open",), seeds=2, frames=48, base=TINY, description="test grid")
