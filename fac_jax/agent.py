"""The FAC agent on DrQ-v2: parameters, acting, and one gradient update (critic then actor).

Read with `losses.py`, which holds the paper's equations.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax
from flax import struct

from fac_jax import losses
from fac_jax.config import AgentConfig
from fac_jax.conv import make_conv
from fac_jax.networks import Actor, Critic, Encoder, per_run, random_shift


@struct.dataclass
class HParams:
    """Float hyper-parameters as arrays, so one program vmaps over a grid of them."""

    lr: jax.Array
    lam: jax.Array
    alpha: jax.Array
    beta: jax.Array
    gamma: jax.Array
    tau: jax.Array
    kl_std: jax.Array

    @classmethod
    def from_config(cls, a: AgentConfig) -> "HParams":
        f = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(lr=f(a.lr), lam=f(a.lam), alpha=f(a.alpha), beta=f(a.beta),
                   gamma=f(a.gamma), tau=f(a.tau), kl_std=f(a.kl_std))


@struct.dataclass
class AgentState:
    encoder: dict
    actor: dict
    critic: dict
    critic_target: dict
    encoder_opt: optax.OptState
    actor_opt: optax.OptState
    critic_opt: optax.OptState


class Networks:
    """The modules of one config for an env of `action_dim` actions (its `action_size`);
    `pixels` adds the conv encoder (identity for state). `vmapped_runs`: the agent will be
    vmapped over runs; the encoder then runs once per run (`networks.per_run`) rather than
    as one grouped convolution, or, with `encoder_conv="im2col"`, batched across runs as
    matrix products."""

    def __init__(self, cfg: AgentConfig, pixels: bool, action_dim: int,
                 vmapped_runs: bool = False):
        self.cfg, self.pixels, self.action_dim = cfg, pixels, action_dim
        self.encoder = (Encoder(cfg.encoder_dtype, conv=make_conv(cfg.encoder_conv)) if pixels
                        else None)
        apply = self.encoder.apply if pixels else None
        # vmapped runs: one encoder pass per run, unless the im2col form batches them as one
        # matrix product (a grouped convolution otherwise)
        looped = pixels and vmapped_runs and cfg.encoder_conv != "im2col"
        self._encode = per_run(apply) if looped else apply
        self.actor = Actor(action_dim, cfg.feature_dim, cfg.hidden_dim, cfg.layernorm_mlp,
                           cfg.init)
        self.critic = Critic(cfg.feature_dim, cfg.hidden_dim, cfg.layernorm_mlp, cfg.init)
        self.optimizer = optax.inject_hyperparams(optax.adam)(learning_rate=1e-4)

    def encode(self, params, obs):
        return self._encode(params, obs) if self.pixels else obs

    def init(self, key, obs_example, hp: HParams) -> AgentState:
        k1, k2, k3 = jax.random.split(key, 3)
        obs = obs_example[None]
        enc = self.encoder.init(k1, obs) if self.pixels else {}
        h = self.encode(enc, obs)
        actor = self.actor.init(k2, h)
        critic = self.critic.init(k3, h, jnp.zeros((1, self.action_dim)))
        opt = lambda p: self._opt_init(p, hp.lr)  # noqa: E731
        return AgentState(encoder=enc, actor=actor, critic=critic, critic_target=critic,
                          encoder_opt=opt(enc), actor_opt=opt(actor), critic_opt=opt(critic))

    def _opt_init(self, params, lr):
        return _with_lr(self.optimizer.init(params), lr)

    def features(self, agent: AgentState, obs):
        return self.encode(agent.encoder, obs)

    def mean_action(self, agent: AgentState, obs, h=None):
        """Actor mean on `obs` (or on its features `h`, if encoded already)."""
        h = self.features(agent, obs) if h is None else h
        return self.actor.apply(agent.actor, h)

    def min_q(self, agent: AgentState, h, action):
        """min(Q1, Q2) on features `h` (from `features`)."""
        q1, q2 = self.critic.apply(agent.critic, h, action)
        return jnp.minimum(q1, q2)


def update(nets: Networks, agent: AgentState, hp: HParams, batch: dict, succ: dict,
           key: jax.Array, std, use_prior) -> tuple[AgentState, dict]:
    """One DrQ-v2 step: the critic (and encoder) on n-step targets (`update_critic`), then the
    actor on -min Q + alpha L_succ + beta L_reg with features detached (`update_actor`),
    then the target EMA. Named scopes (augment, encoder, critic, actor, optimizer, target)
    let a profile split the update's kernels (`fac_jax.trace`)."""
    *k_aug, k_next, k_pi = jax.random.split(key, 5)
    obs, next_obs, succ_obs = augment(nets, k_aug, batch["obs"], batch["next_obs"], succ["obs"])
    agent, h, h_succ, c_metrics = update_critic(nets, agent, hp, batch, obs, next_obs, succ_obs,
                                                k_next, std)
    agent, a_metrics = update_actor(nets, agent, hp, batch, succ, h, h_succ, k_pi, std,
                                    use_prior)
    with jax.named_scope("target"):
        agent = agent.replace(critic_target=optax.incremental_update(
            agent.critic, agent.critic_target, hp.tau))
    return agent, c_metrics | a_metrics


def augment(nets: Networks, keys, obs, next_obs, succ_obs):
    """DrQ's random shift of each pixel batch, one key each (identity on state). The shifted
    uint8 batches are materialized (an optimization barrier): fused into the encoder's
    float conversion, the replay's frame-stack gather and the shift's index arithmetic ran
    once per float element, 20-90x the cost of a copy (docs/performance.md, "Where a pixel
    iteration's time goes")."""
    if not nets.pixels:
        return obs, next_obs, succ_obs
    k1, k2, k3 = keys
    with jax.named_scope("augment"):
        return jax.lax.optimization_barrier(
            (random_shift(k1, obs), random_shift(k2, next_obs), random_shift(k3, succ_obs)))


def update_critic(nets: Networks, agent: AgentState, hp: HParams, batch: dict, obs, next_obs,
                  succ_obs, key, std):
    """The critic and encoder step on the n-step target (Eq. 5's critic, DrQ-v2's loss).
    -> (agent, features of `obs` (detached), of the success samples (or None), metrics)."""
    cfg = nets.cfg
    # next and success-buffer observations pass the (pre-update) encoder without gradient,
    # in one batch: one conv pass instead of two; without a success buffer (DrQ-v2) only
    # the next observations do, and L_succ is 0
    n = next_obs.shape[0]
    rest = [next_obs, succ_obs.astype(next_obs.dtype)] if cfg.use_success_buffer else [next_obs]
    with jax.named_scope("encoder"):
        h_rest = jax.lax.stop_gradient(nets.encode(agent.encoder, jnp.concatenate(rest)))
    h_next, h_succ = h_rest[:n], (h_rest[n:] if cfg.use_success_buffer else None)

    def critic_loss_fn(params):
        enc, critic = params
        with jax.named_scope("encoder"):
            h = nets.encode(enc, obs)
        with jax.named_scope("critic"):
            mu_next = nets.actor.apply(agent.actor, h_next)
            t_std = std if cfg.target_std is None else cfg.target_std
            a_next = losses.sample_clipped(key, mu_next, t_std, cfg.std_clip)
            tq1, tq2 = nets.critic.apply(agent.critic_target, h_next, a_next)
            y = jax.lax.stop_gradient(
                losses.nstep_target(batch["return"], batch["discount"], tq1, tq2))
            q1, q2 = nets.critic.apply(critic, h, batch["action"])
            loss = losses.critic_loss(q1, q2, y, batch["valid"])
        return loss, (h, {"critic_loss": loss, "q": q1.mean(), "q_max": jnp.maximum(q1, q2).max(),
                          "target_q": y.mean(), "target_q_max": y.max()})

    (_, (h, metrics)), (g_enc, g_critic) = jax.value_and_grad(critic_loss_fn, has_aux=True)(
        (agent.encoder, agent.critic))
    critic, critic_opt = _apply(nets, agent.critic, agent.critic_opt, g_critic, hp.lr)
    enc, enc_opt = _apply(nets, agent.encoder, agent.encoder_opt, g_enc, hp.lr)
    agent = agent.replace(encoder=enc, critic=critic, encoder_opt=enc_opt, critic_opt=critic_opt)
    return agent, jax.lax.stop_gradient(h), h_succ, metrics


def update_actor(nets: Networks, agent: AgentState, hp: HParams, batch: dict, succ: dict, h,
                 h_succ, key, std, use_prior):
    """The actor step on -min Q + alpha L_succ + beta L_reg (Eq. 1 with Eqs. 6-7), on detached
    features `h` (replay) and `h_succ` (success buffer; None: no L_succ). -> (agent, metrics)."""
    cfg = nets.cfg
    kl_std = jnp.where(hp.kl_std > 0, hp.kl_std, std)

    def actor_means(actor):  # the actor's mean on replay and on success-buffer samples
        mu = nets.actor.apply(actor, h)
        return mu, (mu if h_succ is None else nets.actor.apply(actor, h_succ))

    def actor_loss_fn(means):
        mu, succ_mu = means
        a = losses.sample_clipped(key, mu, std, cfg.std_clip)
        q1, q2 = nets.critic.apply(agent.critic, h, a)
        succ_valid = jnp.zeros(mu.shape[0]) if h_succ is None else succ["valid"]
        return losses.actor_loss(jnp.minimum(q1, q2), mu, kl_std, batch["prior_action"], succ_mu,
                                 succ["action"], succ_valid, hp.alpha, hp.beta, use_prior)

    with jax.named_scope("actor"):
        # the loss is differentiated w.r.t. the means, then pulled back to the parameters: the
        # same gradient, and the terms' pulls on the action are read off for the metrics
        means, pull_back = jax.vjp(actor_means, agent.actor)
        (a_loss, metrics), g_means = jax.value_and_grad(actor_loss_fn, has_aux=True)(means)
        (g_actor,) = pull_back(g_means)
        metrics |= _action_pulls(means, g_means, batch["prior_action"], succ, h_succ is None,
                                 kl_std, hp.beta * use_prior)
    actor, actor_opt = _apply(nets, agent.actor, agent.actor_opt, g_actor, hp.lr)
    weighted = {"alpha_l_succ": hp.alpha * metrics["l_succ"],
                "beta_l_reg": hp.beta * metrics["l_reg"]}
    return (agent.replace(actor=actor, actor_opt=actor_opt),
            metrics | weighted | {"actor_loss": a_loss})


def _action_pulls(means, g_means, prior_action, succ, no_succ, std, beta) -> dict:
    """Per-sample gradient norms w.r.t. the actor's mean action of the actor loss's terms
    (Eq. 1): `grad_q` of -min Q, `grad_reg` of beta*L_reg, `grad_succ` of alpha*L_succ (valid
    rows); `actor_saturated`: the fraction of mean-action entries beyond 0.99 in magnitude."""
    mu, _ = means
    g_mu, g_succ = g_means
    n = mu.shape[0]
    reg = beta * (mu - prior_action) / jnp.square(std)  # d(beta*KL)/d(mu) per sample
    norm = lambda g: jnp.sqrt(jnp.sum(jnp.square(g), axis=-1))  # noqa: E731
    out = {"grad_q": jnp.mean(norm(n * g_mu - reg)), "grad_reg": jnp.mean(norm(reg)),
           "actor_saturated": jnp.mean((jnp.abs(mu) > 0.99).astype(jnp.float32))}
    valid = jnp.zeros(n) if no_succ else succ["valid"]
    n_valid = jnp.maximum(jnp.sum(valid), 1.0)
    out["grad_succ"] = jnp.sum(valid * norm(n_valid * g_succ)) / n_valid
    return out


def _with_lr(opt_state, lr):
    """The injected-hyperparameter state with this run's learning rate (a new state)."""
    return opt_state._replace(hyperparams=opt_state.hyperparams | {"learning_rate": lr})


def _apply(nets, params, opt_state, grads, lr):
    with jax.named_scope("optimizer"):
        updates, opt_state = nets.optimizer.update(grads, _with_lr(opt_state, lr), params)
        return optax.apply_updates(params, updates), opt_state
