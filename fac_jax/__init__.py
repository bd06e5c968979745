"""FAC (Foundation-guided Actor-Critic) on a DrQ-v2 backbone, in JAX.

    from fac_jax import TrainConfig, make_train, preset
"""

from fac_jax.config import AgentConfig, PriorConfig, TrainConfig, preset
from fac_jax.train import TrainState, make_train

__all__ = ["AgentConfig", "PriorConfig", "TrainConfig", "preset", "make_train", "TrainState"]
