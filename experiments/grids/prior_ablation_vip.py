"""Fig. 8a on door-open with the clean expert policy prior and a VIP value prior trained on
door-open alone: every variant except "w/o value prior" (oracle(0): M_V = 0) shaping with that
VIP potential (the built-in `prior-ablation` starts from the `weak` prior and the eight-task
state VIP instead).

    fac sweep experiments/grids/prior_ablation_vip.py --tasks door-open

The weights, shipped as `priors/weights/vip-state-door-open.msgpack` and named
`vip-state-door-open`, were trained on door-open only (python -m priors.vip --tasks door-open
--obs-type state --out priors/weights/vip-state-door-open.msgpack); for other tasks train a VIP
on them and point VIP at it (`vip:PATH`).
"""

from fac_jax.sweep import Grid, Variant

VIP = {"prior.value": "vip-state-door-open"}

GRID = Grid(
    "prior-ablation-vip", (
        Variant("FAC", overrides=VIP),
        Variant("w/o policy prior", overrides=VIP | {"agent.beta": 0.0}),
        Variant("w/o value prior", overrides={"prior.value": "oracle(0)"}),
        Variant("w/o success prior", overrides=VIP | {"agent.lam": 0.0, "agent.alpha": 0.0}),
        Variant("w/o success buffer", overrides=VIP | {"agent.alpha": 0.0})),
    tasks=("door-open",),
    description="Fig. 8a: each foundation prior removed in turn, with a VIP value prior (state, "
                "trained on door-open)")
