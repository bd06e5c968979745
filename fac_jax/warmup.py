"""The `drqv2-warmup` baseline's actor pre-training: behaviour cloning on the first N
successful episodes of the policy prior (the paper's 10 demos), before RL starts."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

import priors


def collect_prior_demos(venv, prior, key, rounds: int):
    """`rounds` x num_envs prior episodes (`priors.rollout` in `venv`, a `mjx_envs.BatchedEnv`)
    -> (obs [R*H*E, ...], actions, episode ids, each step's episode success (0/1), number of
    episodes)."""
    steps = venv.episode_steps

    def episode(key):
        r = priors.rollout(venv, prior, key, record=lambda s, a, s2: (s.obs, a))
        obs, acts = r.records
        return obs, acts, jnp.broadcast_to(r.won, (steps, venv.num_envs))

    obs, acts, won = jax.lax.map(episode, jax.random.split(key, rounds))  # [R, H, E, ...]
    e = venv.num_envs
    ep_id = jnp.broadcast_to(jnp.arange(rounds)[:, None, None] * e + jnp.arange(e), won.shape)
    flat = lambda x: x.reshape((-1,) + x.shape[3:])  # noqa: E731
    return flat(obs), flat(acts), flat(ep_id), flat(won), rounds * e


def pretrain_actor(nets, agent, demos, num_demos: int, steps: int, lr: float, key):
    """Adam on the MSE between the actor's mean and the demo actions, over steps of the first
    `num_demos` successful episodes (none -> the actor is returned unchanged)."""
    obs, acts, ep_id, won, n_ep = demos
    ep_won = jnp.zeros(n_ep).at[ep_id].max(won)
    keep_ep = (jnp.cumsum(ep_won) <= num_demos) & (ep_won > 0)
    weight = keep_ep[ep_id].astype(jnp.float32)
    opt = optax.adam(lr)
    feats = jax.lax.stop_gradient(nets.encode(agent.encoder, obs))

    def loss_fn(actor, idx):
        mu = nets.actor.apply(actor, feats[idx])
        w = weight[idx]
        return jnp.sum(w * jnp.sum(jnp.square(mu - acts[idx]), -1)) / jnp.maximum(w.sum(), 1.0)

    def step(c, k):
        actor, st = c
        p = weight / jnp.maximum(weight.sum(), 1.0)
        idx = jax.random.choice(k, weight.shape[0], (256,), p=jnp.where(weight.sum() > 0, p,
                                                                       1.0 / weight.shape[0]))
        loss, g = jax.value_and_grad(loss_fn)(actor, idx)
        upd, st = opt.update(g, st, actor)
        actor = jax.tree.map(lambda a, b: jnp.where(weight.sum() > 0, a, b),
                             optax.apply_updates(actor, upd), actor)
        return (actor, st), loss

    (actor, _), losses = jax.lax.scan(step, (agent.actor, opt.init(agent.actor)),
                                      jax.random.split(key, steps))
    return agent.replace(actor=actor), {"warmup_bc_loss": losses[-1],
                                        "warmup_demos": keep_ep.sum()}
