"""`weak`: a policy prior about as strong as the paper's, task by task.

The paper's policy prior (a diffusion policy distilled from noisy data) succeeds on its own
0-45% of the time, differently per task (App. Tab. 2, `PAPER_PRIOR_RATES`). `weak` is, per
task, the scripted expert discretized with each step's action replaced by U[-1, 1]^4 with
probability p_task (`expert+discretize+uniform(p_task)`): p_task is the smallest level on a grid
whose measured success over random resets is at most the paper's rate plus a tolerance, i.e.
the most informative prior of this family that is not stronger than the paper's (MT10's other
tasks: `OTHER_TARGET`). The levels and the rates they were chosen by live in
`priors/weights/weak.json`, written by `python -m priors.calibrate`.

    priors.make_policy("weak", "door-open")          # what fac train --prior.policy weak builds
    priors.make_policy("weak+invert(0.2)", "hammer")  # corruptions stack after it
"""

from __future__ import annotations

import json
import os

# App. Tab. 2: the policy prior's own success rate per task
PAPER_PRIOR_RATES = {"drawer-open": 0.05, "drawer-close": 0.10, "button-press-topdown": 0.45,
                     "window-close": 0.30, "door-open": 0.0, "door-unlock": 0.0,
                     "bin-picking": 0.0, "hammer": 0.15}
# MT10's tasks beyond the paper's eight have no paper rate: 0.10, between the paper's median
# (0.075) and mean (0.13)
OTHER_TARGET = 0.10
FAMILY = "expert+discretize+uniform({p:g})"
TABLE = "weak.json"


def target_rate(task: str) -> float:
    """The success rate `weak` is calibrated to on `task` (canonical name)."""
    return PAPER_PRIOR_RATES.get(task, OTHER_TARGET)


def family_spec(p: float) -> str:
    """The corrupted expert of uniform-replacement level p."""
    return FAMILY.format(p=p)


def load_table(path: str) -> dict:
    """The calibration record: {"tasks": {task: {"p": ..., ...}}, ...}."""
    with open(path) as f:
        return json.load(f)


def weak_spec(task: str | None, path: str) -> str:
    """The spec `weak` stands for on `task` (a clear error where none is calibrated)."""
    from mjx_envs.names import canonical_task

    if task is None:
        raise ValueError("the `weak` policy prior is calibrated per task: give a task")
    if not os.path.isfile(path):
        raise ValueError(f"no calibrated `weak` prior ({path} is missing); make it with "
                         "`python -m priors.calibrate`")
    name, tasks = canonical_task(task), load_table(path)["tasks"]
    if name not in tasks:
        raise ValueError(f"the `weak` policy prior is not calibrated for {task!r}; "
                         f"calibrated: {', '.join(tasks)} (python -m priors.calibrate --tasks "
                         f"{name})")
    return family_spec(tasks[name]["p"])


__all__ = ["PAPER_PRIOR_RATES", "OTHER_TARGET", "FAMILY", "target_rate", "family_spec",
           "load_table", "weak_spec"]
