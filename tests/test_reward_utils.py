import numpy as np
import pytest
from metaworld.utils import reward_utils as mw

from mjx_envs import reward_utils


@pytest.mark.parametrize("sigmoid", ["gaussian", "long_tail", "reciprocal", "hyperbolic",
                                     "linear", "quadratic", "tanh_squared"])
def test_tolerance_matches_metaworld(sigmoid):
    rng = np.random.default_rng(0)
    for x, margin in zip(rng.uniform(-0.5, 0.5, 50), rng.uniform(0.0, 0.3, 50)):
        ours = float(reward_utils.tolerance(x, (0.0, 0.05), margin, sigmoid))
        assert ours == pytest.approx(mw.tolerance(x, (0.0, 0.05), margin, sigmoid), abs=1e-5)


def test_tolerance_zero_margin_is_indicator():
    assert float(reward_utils.tolerance(0.02, (0, 0.05), 0.0)) == 1.0
    assert float(reward_utils.tolerance(0.2, (0, 0.05), 0.0)) == 0.0


def test_hamacher_matches_metaworld():
    rng = np.random.default_rng(1)
    for a, b in rng.uniform(0, 1, (50, 2)):
        assert float(reward_utils.hamacher_product(a, b)) == pytest.approx(
            mw.hamacher_product(a, b), abs=1e-5)
    assert float(reward_utils.hamacher_product(0.0, 0.0)) == 0.0
