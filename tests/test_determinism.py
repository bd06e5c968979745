"""experiments/determinism.py: the comparison that reports where two runs part."""

import numpy as np

from experiments.determinism import compare, params_rel_diff


def test_compare_reports_the_first_diverging_iteration_and_the_size():
    a = {"q": np.array([1.0, 2.0, 3.0, 4.0]), "obs": np.zeros((4, 2)), "same": np.arange(4)}
    b = {"q": np.array([1.0, 2.0, 3.5, 4.25]), "obs": np.zeros((4, 2)), "same": np.arange(4)}
    b["obs"][1, 1] = np.nan
    a["obs"][1, 1] = np.nan  # NaN in both places is equal
    assert compare(a, b) == {"q": {"max_abs_diff": 0.5, "first_diverging_iteration": 2}}
    assert params_rel_diff({"w": np.ones(4)}, {"w": np.ones(4)}) == 0.0
    assert abs(params_rel_diff({"w": np.ones(4)}, {"w": np.full(4, 1.5)}) - 0.5) < 1e-6
