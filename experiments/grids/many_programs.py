"""Five small pixel programs for one process: each variant its own `agent.hidden_dim`, so no two
share a compiled program. `experiments/gpu/many_programs.sh` runs it in one process with and
without `fac_jax.gpu_capture`'s settings (a pixel sweep once died at its fourth program's
compile on an H200; docs/limits.md).

    fac sweep experiments/grids/many_programs.py --out sweeps/many
"""

from fac_jax.sweep import Grid, Variant

SMALL = {"obs_type": "pixels", "num_envs": 2, "seed_frames": 400, "replay_size": 4000,
         "eval_every_frames": 1000, "eval_episodes": 2, "success_buffer_episodes": 8,
         "agent.batch_size": 64}

GRID = Grid("many-programs", tuple(
    Variant(f"hidden {h}", overrides={"agent.hidden_dim": h}) for h in (64, 128, 192, 256, 320)
), tasks=("drawer-close",), seeds=1, frames=2000, base=SMALL,
    description="five pixel programs in one process (CUDA graph capture across programs)")
