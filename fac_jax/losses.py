"""FAC's equations, one function each (rlfp-fac-paper.tex Sec. 3.2, Eq. 1; App. B)."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def shaped_reward(success_prior, value_s, value_next, lam, gamma):
    """R_G2 = lambda * M_R(s') + gamma * M_V(s') - M_V(s)   (Sec. 3.2, 'Foundation-guided
    Actor-Critic'; the potential-based shaping F of App. A)."""
    return lam * success_prior + gamma * value_next - value_s


def gaussian_kl(mu_p, mu_q, sigma):
    """KL(N(mu_p, sigma^2 I) || N(mu_q, sigma^2 I)) = ||mu_p - mu_q||^2 / (2 sigma^2), the form
    of L_reg and L_succ when both Gaussians share the actor's current std (see `actor_loss`)."""
    return jnp.sum(jnp.square(mu_p - mu_q), axis=-1) / (2.0 * jnp.square(sigma))


def nstep_target(ret, discount, q1_next, q2_next):
    """y = sum_{i<n} gamma^i r_{t+i} + gamma^n min_k Q_target_k(s_{t+n}, a_{t+n})  (Eq. 1, App. B)."""
    return ret + discount * jnp.minimum(q1_next, q2_next)


def critic_loss(q1, q2, target, weight):
    """L_critic = E[(Q_k(s, a) - y)^2], summed over the twin critics (Eq. 1)."""
    err = jnp.square(q1 - target) + jnp.square(q2 - target)
    return jnp.sum(weight * err) / jnp.maximum(jnp.sum(weight), 1.0)


def actor_loss(q_min, mu, sigma, prior_action, succ_mu, succ_action, succ_valid, alpha, beta,
               use_prior):
    """L_actor = -E[min_k Q_k(s, pi(s))] + alpha * L_succ + beta * L_reg   (Eq. 1), with
    L_reg  = KL(pi(s), N(M_pi(s), sigma^2)) on replay samples and
    L_succ = KL(pi(s), N(a, sigma^2)) on success-buffer samples (only when it holds any).
    sigma is the paper's sigma-hat (`AgentConfig.kl_std`, or the actor's own scheduled std):
    with both Gaussians of that std, each KL is a squared mean distance over 2 sigma^2."""
    l_q = -jnp.mean(q_min)
    l_reg = jnp.mean(gaussian_kl(mu, prior_action, sigma)) * use_prior
    n_succ = jnp.sum(succ_valid)
    l_succ = jnp.sum(succ_valid * gaussian_kl(succ_mu, succ_action, sigma)) / jnp.maximum(n_succ, 1.0)
    total = l_q + alpha * l_succ + beta * l_reg
    return total, {"actor_q": -l_q, "l_reg": l_reg, "l_succ": l_succ}


def sample_clipped(key, mu, sigma, clip):
    """a = mu + eps, eps ~ clip(N(0, sigma^2), -c, c), then into [-1, 1] (App. B; DrQ-v2's
    TruncatedNormal sample). `clip=None` leaves eps unclipped, as DrQ-v2 acts
    (`dist.sample(clip=None)`); c applies to the actor-loss and TD-target actions. The bound
    passes the gradient straight through to mu, as DrQ-v2's `_clamp` does, so -Q still pulls
    a saturated action."""
    eps = sigma * jax.random.normal(key, mu.shape)
    eps = eps if clip is None else jnp.clip(eps, -clip, clip)
    x = mu + eps
    return x + jax.lax.stop_gradient(jnp.clip(x, -1.0, 1.0) - x)


def linear_std(step, init, final, duration):
    """DrQ-v2's `linear(init, final, duration)` schedule over agent steps."""
    mix = jnp.clip(step / duration, 0.0, 1.0)
    return (1.0 - mix) * init + mix * final
