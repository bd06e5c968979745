"""Priors by name: `make_policy/make_value/make_success(spec)` parse a spec string
("expert+invert(0.2)", "oracle(0.5)", "noisy(0.017,0.099)", "learned:PATH") into a prior;
`register_policy/register_value/register_success` add names. The shipped weights
(`priors/weights/`) go by name: the `distilled` policy, the `learned` and `learned-replay`
success classifiers, the `vip-state`, `vip-state-door-open` and `vip` (pixels) values, the `weak`
policy's calibration."""

from __future__ import annotations

import re

import jax.numpy as jnp

from mjx_envs.names import ACTION_SIZE, canonical_task, task_entry

from priors.base import PRIOR_KINDS, PolicyPrior, SuccessPrior, ValuePrior
from priors.corruptions import apply_corruptions
from priors.experts import expert_action, expert_for
from priors.plan import plan_policy
from priors.success_detectors import ground_truth, no_success, noisy
from priors.value_models import no_value, oracle

POLICY_PRIORS = ("expert", "plan", "none")
VALUE_PRIORS = ("oracle", "none")
SUCCESS_PRIORS = ("ground_truth", "noisy", "none")

_CALL = re.compile(r"^(\w+)(?:\(([^)]*)\))?$")
_REGISTERED: dict[str, dict] = {kind: {} for kind in PRIOR_KINDS}


def register_policy(name: str, factory) -> None:
    """Makes `make_policy(name)` (and so `fac train --prior.policy name`) build `factory()`;
    corruptions compose on it (`"name+invert(0.2)"`)."""
    _REGISTERED["policy"][name] = factory


def register_value(name: str, factory) -> None:
    """Makes `make_value(name)` (and so `fac train --prior.value name`) build `factory()`;
    e.g. register_value("reach", reach_value)."""
    _REGISTERED["value"][name] = factory


def register_success(name: str, factory) -> None:
    """Makes `make_success(name)` (and so `fac train --prior.success name`) build
    `factory()`."""
    _REGISTERED["success"][name] = factory


def expert_policy() -> PolicyPrior:
    """Meta-World's scripted experts ported to JAX, picked per row by task id."""
    return PolicyPrior(params=(), act_fn=lambda p, inp, c, k: (expert_action(inp.state,
                                                                           inp.task_id), c),
                       name="expert")


def no_policy() -> PolicyPrior:
    """`none`: zero action, and FAC drops the prior KL term (the paper's 'w/o policy prior')."""
    return PolicyPrior(params=(), act_fn=lambda p, inp, c, k: (jnp.zeros(
        inp.batch_shape + (ACTION_SIZE,)), c), name="none", active=False)


def _split_call(spec: str, known: tuple[str, ...], what: str) -> tuple[str, list[float]]:
    m = _CALL.match(spec.strip())
    if not m or m.group(1) not in known:
        raise ValueError(f"unknown {what} prior {spec!r}; known: {', '.join(known)}")
    args = [a for a in (m.group(2) or "").split(",") if a.strip()]
    try:
        return m.group(1), [float(a) for a in args]
    except ValueError:
        raise ValueError(f"{what} prior {spec!r}: arguments must be numbers") from None


# names of shipped weights: spec name -> file in priors/weights/
SHIPPED = {"distilled": "distilled.msgpack", "vip": "vip.msgpack", "vip-state": "vip-state.msgpack",
           "vip-state-door-open": "vip-state-door-open.msgpack", "learned": "success.msgpack",
           "learned-replay": "success-replay.msgpack", "weak": "weak.json"}
# spec name -> (the command that trains its weights, the spec that loads them from a path)
_TRAIN = {"distilled": ("python -m priors.distilled", "distilled"),
          "vip": ("python -m priors.vip --obs-type pixels", "vip"),
          "vip-state": ("python -m priors.vip --obs-type state", "vip"),
          "vip-state-door-open": ("python -m priors.vip --obs-type state --tasks door-open", "vip"),
          "learned": ("python -m priors.learned_success", "learned"),
          "learned-replay": (("python -m experiments.success_replay --out DIR && python -m "
                              "priors.learned_success --data DIR/*.npz"), "learned")}


def _by_name(spec: str, loader: str) -> str:
    """A shipped name whose weights `loader:PATH` loads ("vip-state" for "vip") -> that spec
    with the shipped path; any other spec unchanged."""
    return f"{loader}:{_shipped(spec)}" if _TRAIN.get(spec, ("", ""))[1] == loader else spec


def _shipped(name: str) -> str:
    """The shipped weights file of `name`, or a one-line ValueError saying how to make it."""
    import os

    from priors import weights_path

    path = weights_path(SHIPPED[name])
    if not os.path.isfile(path):
        cmd, loader = _TRAIN[name]
        raise ValueError(f"no shipped {name!r} weights ({path} is missing); train them with "
                         f"`{cmd} --out PATH` and pass {loader}:PATH")
    return path


def make_policy(spec: str = "expert", task: str | None = None) -> PolicyPrior:
    """`task` (optional) checks that the prior covers it. `distilled` loads the shipped
    distilled policy, `distilled:PATH` weights trained by `python -m priors.distilled`;
    `weak` (needs `task`) the corrupted expert calibrated to the paper's prior's success on
    that task (`priors.weak`)."""
    base, *corruptions = spec.split("+")
    if base == "weak":
        from priors.weak import weak_spec
        from priors import weights_path
        resolved = weak_spec(task, weights_path(SHIPPED["weak"]))
        prior = make_policy(resolved, task)
        return apply_corruptions(prior.replace(name=f"weak[{resolved}]"), corruptions)
    if base in _REGISTERED["policy"]:
        return apply_corruptions(_REGISTERED["policy"][base](), corruptions)
    base = _by_name(base, "distilled")
    if base.startswith("distilled:"):
        from priors.learned import load_distilled  # flax, loaded when a trained prior is
        return apply_corruptions(load_distilled(base.split(":", 1)[1], task), corruptions)
    name, args = _split_call(base, POLICY_PRIORS, "policy")
    if args:
        raise ValueError(f"policy prior {name!r} takes no arguments")
    if task is not None and name == "expert":
        if expert_for(task) is None:
            raise ValueError(f"no expert for {task!r} yet (priors.experts has no port of "
                             f"{task_entry(task).policy})")
    prior = {"expert": expert_policy, "plan": plan_policy, "none": no_policy}[name]()
    return apply_corruptions(prior, corruptions)


def make_value(spec: str = "oracle", task: str | None = None) -> ValuePrior:
    """`vip:PATH` loads a phi trained by `python -m priors.vip` (refused for a `task` it has
    no goal for); `vip` the shipped pixel one, `vip-state` the shipped one on the 39-float
    state (it serves pixel runs too: priors read the state the env keeps), `vip-state-door-open`
    a state one trained on door-open alone."""
    if spec in _REGISTERED["value"]:
        return _REGISTERED["value"][spec]()
    spec = _by_name(spec, "vip")
    if spec.startswith("vip:"):
        from priors.learned import load_vip
        return load_vip(spec.split(":", 1)[1], task)
    name, args = _split_call(spec, VALUE_PRIORS, "value")
    if name == "none":
        return no_value()
    return oracle(*args)


def make_success(spec: str = "ground_truth", task: str | None = None) -> SuccessPrior:
    """`learned:PATH` loads a classifier trained by `python -m priors.learned_success`
    (refused for a `task` it was not trained on); `learned` the shipped one trained on scripted
    rollouts, `learned-replay` the shipped one trained on FAC runs' replay (the paper's way)."""
    if spec in _REGISTERED["success"]:
        return _REGISTERED["success"][spec]()
    spec = _by_name(spec, "learned")
    if spec.startswith("learned:"):
        from priors.learned import load_learned_success
        return load_learned_success(spec[len("learned:"):], task)
    name, args = _split_call(spec, SUCCESS_PRIORS, "success")
    if name == "noisy":
        if len(args) != 2:
            raise ValueError("noisy success prior needs two rates: noisy(fp,fn)")
        return noisy(*args)
    if args:
        raise ValueError(f"success prior {name!r} takes no arguments")
    return ground_truth() if name == "ground_truth" else no_success()


def available(task: str) -> dict[str, bool]:
    """Which priors exist for `task`: the scripted `expert`, a default `plan`, the calibrated
    `weak` policy, and the shipped learned weights (`distilled` policy, `vip-state` value,
    `learned` success classifier; priors/weights/). The
    oracle value, ground-truth and noisy success priors exist for every task."""
    from priors import weights_path
    from priors.learned import trained_tasks
    from priors.plan import DEFAULT_PLANS

    name = canonical_task(task)
    from priors.weak import load_table

    return {"expert": expert_for(name) is not None, "plan": name in DEFAULT_PLANS,
            "weak": name in load_table(weights_path(SHIPPED["weak"]))["tasks"],
            "distilled": name in trained_tasks(weights_path(SHIPPED["distilled"])),
            "vip_state": name in trained_tasks(weights_path(SHIPPED["vip-state"])),
            "learned_success": name in trained_tasks(weights_path(SHIPPED["learned"]))}
