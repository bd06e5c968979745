"""Fig. 5a with a VIP value prior, the kind the paper uses: the built-in `prior-ablation`, every
variant except "w/o value prior" (oracle(0): M_V = 0) shaping with a VIP potential instead of
our default staged `oracle` potential.

    fac sweep experiments/grids/prior_ablation_vip.py --tasks door-open

The weights, shipped as `priors/weights/vip-state-door-open.msgpack`, were trained on door-open
only (python -m priors.vip --tasks door-open --obs-type state --out
priors/weights/vip-state-door-open.msgpack); for other tasks train a VIP on them and point VIP
at it.
"""

import dataclasses

import priors
from fac_jax.sweep import BUILTIN

VIP = priors.weights_path("vip-state-door-open.msgpack")

_base = BUILTIN["prior-ablation"]
GRID = dataclasses.replace(
    _base, name="prior-ablation-vip", tasks=("door-open",),
    variants=tuple(v if "prior.value" in v.overrides else
                   dataclasses.replace(v, overrides={**v.overrides, "prior.value": f"vip:{VIP}"})
                   for v in _base.variants),
    description=_base.description + ", with a VIP value prior (state, trained on door-open)")
