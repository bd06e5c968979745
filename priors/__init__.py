"""Foundation priors for FAC, swappable by name (see `priors.base` for the interface).

    policy  = priors.make_policy("expert+discretize+uniform(0.2)")
    value   = priors.make_value("oracle")
    success = priors.make_success("noisy(0.017,0.099)")

Policy priors: `expert` (scripted, JAX), `weak` (the expert corrupted per task to the paper's
prior's own success rate: `priors.weak`, `python -m priors.calibrate`), `plan` (code-as-policy
skills), `distilled:PATH` (BC network, `python -m priors.distilled`), `none`; followed by
`+`-joined corruptions `discretize` (or `discretize(p)`: per step with probability p), `uniform(p)`, `invert(p)`. Value priors: `oracle`,
`oracle(scale)`, `vip:PATH` (`python -m priors.vip`), `none`. Success priors: `ground_truth`,
`noisy(fp,fn)`, `learned:PATH` (classifier, `python -m priors.learned_success`), `none`.
`rollout(venv, prior, key)`: a policy prior acting alone in a batched env (`priors.rollouts`).
Shipped weights: `priors/weights/` (`weights_path`).
"""

from __future__ import annotations

import importlib
import os

WEIGHTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "weights")


def weights_path(name: str) -> str:
    """A shipped weights file (`priors/weights/`: the learned success classifier and the
    distilled policy, with their training records as .json)."""
    return os.path.join(WEIGHTS, name)


# Loaded on first use, so that `import priors` (e.g. for `weights_path` in a grid file) does
# not load JAX.
_LAZY = {
    "priors.base": ("PolicyPrior", "PriorInput", "SuccessPrior", "ValuePrior", "act",
                    "init_carry", "prior_input", "reset_carry", "success", "value"),
    "priors.corruptions": ("apply_corruptions",),
    "priors.experts": ("EXPERTS", "expert_action", "expert_for"),
    "priors.callback": ("from_callable",),
    "priors.plan": ("plan_policy",),
    "priors.rollouts": ("Rollout", "prior_rollout", "rollout"),
    "priors.success_detectors": ("ground_truth", "no_success", "noisy"),
    "priors.value_models": ("no_value", "oracle"),
    "priors.specs": ("POLICY_PRIORS", "VALUE_PRIORS", "SUCCESS_PRIORS", "register_policy",
                     "register_value", "register_success", "expert_policy", "no_policy",
                     "make_policy", "make_value", "make_success", "available"),
}
_WHERE = {name: mod for mod, names in _LAZY.items() for name in names}


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    if name == "plan":
        return importlib.import_module("priors.plan")
    raise AttributeError(f"module 'priors' has no attribute {name!r}")


__all__ = ["weights_path", *_WHERE]
