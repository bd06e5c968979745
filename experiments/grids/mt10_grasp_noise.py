"""The grasp tasks of MT10 (push, pick-place, peg-insert-side) under two behaviour-noise
schedules: FAC with the clean expert prior, the actor's std falling 1 -> 0.1 over DrQ-v2's
100k agent steps (DrQ-v2's easy schedule; the paper gives 1 -> 0.1 without a length: still
0.55 at 100k frames) or over 25k (0.1 from 50k
frames on). A noisy grasp drops the object (Meta-World's own scripted policy succeeds on push
0.40 and pick-place 0.30 of the time under N(0, 0.6^2) action noise), so under that
schedule these tasks see few successful episodes within 100k frames.

    fac sweep experiments/grids/mt10_grasp_noise.py --out sweeps/grasp-noise
    fac sweep experiments/grids/mt10_grasp_noise.py --out sweeps/grasp-noise \\
        --set agent.hidden_dim=256 agent.layernorm_mlp=true    # as measured on a 2-core CPU
"""

from fac_jax.sweep import Grid, Variant

EXPERT = {"prior.policy": "expert"}
GRID = Grid(
    "mt10-grasp-noise",
    (Variant("FAC expert, std 1 -> 0.1 over 100k steps", overrides=EXPERT),
     Variant("FAC expert, std 1 -> 0.1 over 25k steps",
             overrides=EXPERT | {"agent.std_steps": 25_000})),
    tasks=("push", "pick-place", "peg-insert-side"), seeds=2, frames=100_000,
    base={"eval_every_frames": 5000},
    description="MT10's grasp tasks under the paper's and a 4x shorter noise schedule")
