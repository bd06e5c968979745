"""On-device replay and success buffers, pure functions over pytrees.

Replay: laid out per env, `[num_envs, capacity, ...]`, with one circular write pointer for all
envs (they step together), so an insert is one `dynamic_update_slice`, never a roll. Pixel
envs store one 84x84x3 frame per row; frame stacks are rebuilt at sampling from the rows'
step-in-episode counters, and the last frame of each finished episode goes to a small per-env
ring of final frames. State envs store the next observation per row (39 floats).

n-step windows never cross an episode's end: a window that meets a row marked `last` stops
there and bootstraps from that episode's final observation (time limits are truncations).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from mjx_envs.names import ACTION_SIZE

from fac_jax.config import SUCCESS_RULES


@struct.dataclass
class Replay:
    obs: jax.Array           # [E, C, 39] f32 or [E, C, 84, 84, 3] u8 (one frame)
    next_obs: jax.Array      # [E, C, 39] (state) or [E, F, 84, 84, 3] final frames (pixels)
    action: jax.Array        # [E, C, 4]
    reward: jax.Array        # [E, C]
    prior_action: jax.Array  # [E, C, 4] M_pi(s) at acting time (stateful priors need this)
    last: jax.Array          # [E, C] bool: the episode ended after this row
    env_success: jax.Array   # [E, C] bool: the env's own success flag after the step (not the
                             # success prior's): labels for a classifier trained on replay
    t_in_ep: jax.Array       # [E, C] int32: agent step within its episode
    final_slot: jax.Array    # [E, C] int32: episode number (pixels: its final frame's slot)
    episodes: jax.Array      # [E] int32 finished episodes per env
    slot_owner: jax.Array    # [E, F] int32 episode number held by each final-frame slot
    ptr: jax.Array           # int32, next row to write
    size: jax.Array          # int32, rows written (<= C)


def replay_init(num_envs: int, capacity: int, obs_example: jax.Array, pixels: bool,
                episode_steps: int) -> Replay:
    e, c = num_envs, capacity
    frame = obs_example[..., -3:] if pixels else obs_example
    n_final = c // max(episode_steps, 1) + 2 if pixels else c
    z = lambda shape, dt: jnp.zeros(shape, dt)  # noqa: E731
    return Replay(obs=z((e, c) + frame.shape, frame.dtype),
                  next_obs=z((e, n_final) + frame.shape, frame.dtype),
                  action=z((e, c, ACTION_SIZE), jnp.float32), reward=z((e, c), jnp.float32),
                  prior_action=z((e, c, ACTION_SIZE), jnp.float32), last=z((e, c), bool),
                  env_success=z((e, c), bool), t_in_ep=z((e, c), jnp.int32), final_slot=z((e, c), jnp.int32),
                  episodes=z((e,), jnp.int32), slot_owner=jnp.full((e, n_final), -1, jnp.int32),
                  ptr=jnp.int32(0), size=jnp.int32(0))


def replay_add(buf: Replay, obs, action, reward, prior_action, last, t_in_ep, next_obs,
               pixels: bool, env_success=None) -> Replay:
    """One row per env. `obs`: the observation acted on (pixels: its newest frame is stored);
    `next_obs`: the observation after the step, before any auto-reset (the final one if
    `last`); `env_success`: the env's success flag after the step (None: False)."""
    p = buf.ptr
    put = lambda a, x: jax.lax.dynamic_update_index_in_dim(a, x.astype(a.dtype), p, 1)  # noqa: E731
    e = jnp.arange(obs.shape[0])
    if pixels:
        frame = obs[..., -3:]
        slots = buf.episodes % buf.next_obs.shape[1]
        final = jnp.where(last[:, None, None, None], next_obs[..., -3:], buf.next_obs[e, slots])
        next_store = buf.next_obs.at[e, slots].set(final)
        owner = buf.slot_owner.at[e, slots].set(jnp.where(last, buf.episodes,
                                                          buf.slot_owner[e, slots]))
    else:
        frame = obs
        next_store, owner = put(buf.next_obs, next_obs), buf.slot_owner
    cap = buf.obs.shape[1]
    return buf.replace(obs=put(buf.obs, frame), next_obs=next_store, action=put(buf.action, action),
                       reward=put(buf.reward, reward), prior_action=put(buf.prior_action, prior_action),
                       last=put(buf.last, last),
                       env_success=put(buf.env_success, jnp.zeros_like(last) if env_success is None
                                       else env_success > 0),
                       t_in_ep=put(buf.t_in_ep, t_in_ep),
                       final_slot=put(buf.final_slot, buf.episodes), slot_owner=owner,
                       episodes=buf.episodes + last.astype(jnp.int32),
                       ptr=(p + 1) % cap, size=jnp.minimum(buf.size + 1, cap))


def labelled_states(buf: Replay, envs=None):
    """A state replay's written rows as (next states [N, 39], the env's success flag [N]),
    env by env in row order; `envs` picks which envs (e.g. a held-out few)."""
    if buf.next_obs.ndim != 3:
        raise ValueError("labelled_states reads a state replay (pixels keep frames)")
    envs = np.arange(buf.next_obs.shape[0]) if envs is None else np.asarray(envs)
    n = int(buf.size)
    states = np.asarray(buf.next_obs[envs, :n])  # index first: only those rows leave the device
    return states.reshape(-1, states.shape[-1]), np.asarray(buf.env_success[envs, :n]).reshape(-1)


def _stack(buf: Replay, env, row, frame_stack: int):
    """Frame stack ending at `row`, clipped at the episode's first row -> [B, 84, 84, 3k]."""
    cap = buf.obs.shape[1]
    t = buf.t_in_ep[env, row]
    stack = [buf.obs[env, (row - jnp.minimum(k, t)) % cap] for k in range(frame_stack - 1, -1, -1)]
    return jnp.concatenate(stack, axis=-1)


def replay_sample(buf: Replay, key: jax.Array, batch: int, nstep: int, gamma,
                  frame_stack: int, pixels: bool) -> dict:
    """Uniform n-step windows: obs, action, prior_action, return, discount (gamma^m), next_obs,
    valid (0 for the rare window whose final frame slot was reused)."""
    cap = buf.obs.shape[1]
    k_env, k_row = jax.random.split(key)
    env = jax.random.randint(k_env, (batch,), 0, buf.obs.shape[0])
    oldest = jnp.where(buf.size < cap, 0, buf.ptr)
    lo = frame_stack - 1 if pixels else 0  # keep the stack's rows from the overwritten zone
    k = jax.random.randint(k_row, (batch,), lo, jnp.maximum(buf.size - nstep, lo + 1))
    # materialized: fused into the frame gathers, the draws' threefry hashes ran once per
    # gathered byte (docs/performance.md, "Where a pixel iteration's time goes")
    env, row = jax.lax.optimization_barrier((env, (oldest + k) % cap))
    ret = jnp.zeros(batch)
    alive = jnp.ones(batch, bool)
    disc = jnp.ones(batch)
    end_row = row
    for j in range(nstep):
        r = (row + j) % cap
        ret = ret + jnp.where(alive, disc * buf.reward[env, r], 0.0)
        disc = jnp.where(alive, disc * gamma, disc)
        end_row = jnp.where(alive, r, end_row)
        alive = alive & ~buf.last[env, r]
    ended = buf.last[env, end_row]
    out = {"action": buf.action[env, row], "prior_action": buf.prior_action[env, row],
           "return": ret, "discount": disc}
    if pixels:
        out["obs"] = _stack(buf, env, row, frame_stack)
        nxt = (end_row + 1) % cap
        regular = _stack(buf, env, nxt, frame_stack)
        ep = buf.final_slot[env, end_row]
        slot = ep % buf.next_obs.shape[1]
        # final stack: the episode's last frames then its final frame
        tail = _stack(buf, env, end_row, frame_stack)[..., 3:]
        final = jnp.concatenate([tail, buf.next_obs[env, slot]], axis=-1)
        out["next_obs"] = jnp.where(ended[:, None, None, None], final, regular)
        out["valid"] = jnp.where(ended, buf.slot_owner[env, slot] == ep, True).astype(jnp.float32)
    else:
        out["obs"] = buf.obs[env, row]
        out["next_obs"] = buf.next_obs[env, end_row]
        out["valid"] = jnp.ones(batch)
    return out


@struct.dataclass
class SuccessBuffer:
    """Whole episodes judged successful by M_R, in a ring of `capacity` episodes; episodes are
    staged per env while they run, with whether M_R flagged any of their steps so far
    (`stage_flag`). Stacked pixel observations are stored as their newest
    frame per step (a third of the memory) and re-stacked at sampling, as the env stacks
    them: step t holds frames max(t - k + 1, 0) .. t of its episode."""

    obs: jax.Array      # [S, H, ...] (pixels: [S, H, 84, 84, 3], one frame per step)
    action: jax.Array   # [S, H, 4]
    length: jax.Array   # [S] int32 (0 = empty slot)
    ptr: jax.Array
    count: jax.Array    # episodes ever added
    stage_obs: jax.Array     # [E, H, ...]
    stage_action: jax.Array  # [E, H, 4]
    stage_flag: jax.Array    # [E] bool: M_R flagged a step of the running episode


def success_fill(sb: SuccessBuffer) -> jax.Array:
    """Fraction of the success buffer's episode slots that hold an episode."""
    return jnp.mean((sb.length > 0).astype(jnp.float32))


def success_init(capacity: int, num_envs: int, episode_steps: int, obs_example: jax.Array,
                 frame_stack: int = 1):
    """`frame_stack` > 1: `obs_example` is a stack of that many frames on its last axis."""
    o = obs_example[..., -(obs_example.shape[-1] // frame_stack):] if frame_stack > 1 else obs_example
    return SuccessBuffer(obs=jnp.zeros((capacity, episode_steps) + o.shape, o.dtype),
                         action=jnp.zeros((capacity, episode_steps, ACTION_SIZE), jnp.float32),
                         length=jnp.zeros((capacity,), jnp.int32), ptr=jnp.int32(0),
                         count=jnp.int32(0),
                         stage_obs=jnp.zeros((num_envs, episode_steps) + o.shape, o.dtype),
                         stage_action=jnp.zeros((num_envs, episode_steps, ACTION_SIZE), jnp.float32),
                         stage_flag=jnp.zeros((num_envs,), bool))


def success_stage(sb: SuccessBuffer, obs, action, t_in_ep, last, judged_success,
                  rule: str = "any_step") -> SuccessBuffer:
    """Write this step into each env's staging row (a stacked observation: its newest frame);
    episodes that end are copied into the ring (all in one scatter) if M_R judged them
    successful: at any of their steps (`rule="any_step"`, the paper's "successful
    trajectories identified by M_R", and how evaluation counts success), or at their last
    step (`"final_step"`)."""
    if rule not in SUCCESS_RULES:
        raise ValueError(f"success buffer rule must be one of {SUCCESS_RULES}, got {rule!r}")
    e = jnp.arange(obs.shape[0])
    t = jnp.minimum(t_in_ep, sb.stage_obs.shape[1] - 1)
    stored = obs[..., -sb.stage_obs.shape[-1]:]
    stage_obs = sb.stage_obs.at[e, t].set(stored.astype(sb.stage_obs.dtype))
    stage_action = sb.stage_action.at[e, t].set(action)
    flag = sb.stage_flag | (judged_success > 0)  # cleared below where an episode ends
    keep = last & (flag if rule == "any_step" else judged_success > 0)
    order = jnp.cumsum(keep) - 1
    cap = sb.obs.shape[0]
    slot = jnp.where(keep, (sb.ptr + order) % cap, cap)  # cap = dropped
    n = keep.sum().astype(jnp.int32)
    return sb.replace(obs=sb.obs.at[slot].set(stage_obs, mode="drop"),
                      action=sb.action.at[slot].set(stage_action, mode="drop"),
                      length=sb.length.at[slot].set(t + 1, mode="drop"),
                      ptr=(sb.ptr + n) % cap, count=sb.count + n,
                      stage_obs=stage_obs, stage_action=stage_action, stage_flag=flag & ~last)


def success_sample(sb: SuccessBuffer, key: jax.Array, batch: int, frame_stack: int = 1) -> dict:
    """Uniform (obs, action) pairs over the stored episodes' steps (episodes weighted by
    length); `valid` is 0 while the buffer is empty. `frame_stack` as at `success_init`."""
    k1, k2 = jax.random.split(key)
    weights = sb.length.astype(jnp.float32)
    total = weights.sum()
    ep = jax.random.choice(k1, sb.length.shape[0], (batch,), p=jnp.where(
        total > 0, weights / jnp.maximum(total, 1.0), 1.0 / sb.length.shape[0]))
    t = jnp.floor(jax.random.uniform(k2, (batch,)) * jnp.maximum(sb.length[ep], 1)).astype(jnp.int32)
    ep, t = jax.lax.optimization_barrier((ep, t))  # as in replay_sample
    if frame_stack > 1:
        obs = jnp.concatenate([sb.obs[ep, jnp.maximum(t - j, 0)]
                               for j in range(frame_stack - 1, -1, -1)], axis=-1)
    else:
        obs = sb.obs[ep, t]
    return {"obs": obs, "action": sb.action[ep, t],
            "valid": jnp.broadcast_to(total > 0, (batch,)).astype(jnp.float32)}
