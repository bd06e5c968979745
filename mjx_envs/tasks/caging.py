"""Meta-World's `_gripper_caging_reward` (metaworld/sawyer_xyz_env.py) in jax.numpy."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from mjx_envs import reward_utils


def gripper_caging_reward(env, data, action, obj_pos, obj_init_pos, *, obj_radius: float,
                          pad_success_thresh: float, object_reach_radius: float,
                          xz_thresh: float, desired_gripper_effort: float = 1.0,
                          high_density: bool = False, medium_density: bool = False):
    """Reward for caging `obj_pos` between the pads (y), centring the fingertips on it (x, z)
    and closing the gripper. The Franka finger bodies play the Sawyer's left/right pads."""
    if high_density and medium_density:
        raise ValueError("Can only be either high_density or medium_density")
    left, right = env.finger_pos(data)
    pad_y = jnp.stack([left[1], right[1]])
    pad_to_obj = jnp.abs(pad_y - obj_pos[1])
    pad_to_objinit = jnp.abs(pad_y - obj_init_pos[1])
    margin = jnp.abs(pad_to_objinit - pad_success_thresh)
    cage = [reward_utils.tolerance(pad_to_obj[i], bounds=(obj_radius, pad_success_thresh),
                                   margin=margin[i], sigmoid="long_tail") for i in range(2)]
    caging_y = reward_utils.hamacher_product(cage[0], cage[1])

    tcp = env.tcp_center(data)
    xz = np.array([0, 2])
    xz_margin = jnp.linalg.norm(obj_init_pos[xz] - env.init_tcp[xz]) - xz_thresh
    caging_xz = reward_utils.tolerance(jnp.linalg.norm(tcp[xz] - obj_pos[xz]),
                                       bounds=(0.0, xz_thresh), margin=xz_margin,
                                       sigmoid="long_tail")

    gripper_closed = jnp.minimum(jnp.maximum(0.0, action[-1]),
                                 desired_gripper_effort) / desired_gripper_effort
    caging = reward_utils.hamacher_product(caging_y, caging_xz)
    gripping = jnp.where(caging > 0.97, gripper_closed, 0.0)
    out = reward_utils.hamacher_product(caging, gripping)
    if high_density:
        out = (out + caging) / 2.0
    if medium_density:
        tcp_to_obj = jnp.linalg.norm(obj_pos - tcp)
        tcp_to_obj_init = jnp.linalg.norm(obj_init_pos - env.init_tcp)
        reach = reward_utils.tolerance(tcp_to_obj, bounds=(0.0, object_reach_radius),
                                       margin=jnp.abs(tcp_to_obj_init - object_reach_radius),
                                       sigmoid="long_tail")
        out = (out + reach) / 2.0
    return out
