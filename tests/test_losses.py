"""FAC's equations (`fac_jax.losses`) one by one against hand numbers and closed forms, and
which parameters each loss of `agent.update` moves. All synthetic, no env (the replay's
n-step windows: tests/test_buffers.py)."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

from fac_jax import losses
from fac_jax.agent import HParams, Networks, update
from fac_jax.config import AgentConfig
from fac_jax.networks import random_shift
from mjx_envs.names import ACTION_SIZE

# ---- the equations ----

def test_nstep_target_adds_the_discounted_min_of_the_two_target_critics():
    y = losses.nstep_target(jnp.array([1.0, 2.0, 0.5]), jnp.array([0.5, 0.25, 0.125]),
                            jnp.array([10.0, -4.0, 8.0]), jnp.array([6.0, -2.0, 8.0]))
    np.testing.assert_allclose(np.asarray(y), [1 + 0.5 * 6, 2 - 0.25 * 4, 0.5 + 0.125 * 8])


def test_critic_loss_sums_both_critics_and_averages_over_valid_rows_only():
    q1, q2 = jnp.array([1.0, 2.0, 3.0]), jnp.array([2.0, 2.0, 5.0])
    y, w = jnp.array([0.0, 1.0, 300.0]), jnp.array([1.0, 1.0, 0.0])
    np.testing.assert_allclose(float(losses.critic_loss(q1, q2, y, w)), ((1 + 4) + (1 + 1)) / 2)
    g = jax.grad(lambda q: losses.critic_loss(q, q2, y, w))(q1)
    np.testing.assert_allclose(np.asarray(g), [2 * 1 / 2, 2 * 1 / 2, 0.0])
    assert float(losses.critic_loss(q1, q2, y, jnp.zeros(3))) == 0.0


def _kl_closed_form(m0, s0, m1, s1):
    """KL(N(m0, S0) || N(m1, S1)), the general formula (trace, Mahalanobis, log-det)."""
    k, inv = len(m0), np.linalg.inv(s1)
    d = m1 - m0
    return 0.5 * (np.trace(inv @ s0) + d @ inv @ d - k
                  + np.log(np.linalg.det(s1) / np.linalg.det(s0)))


def test_gaussian_kl_matches_the_closed_form_kl_with_shared_sigma():
    rng = np.random.default_rng(0)
    mu_p, mu_q = rng.uniform(-1, 1, (5, 4)), rng.uniform(-1, 1, (5, 4))
    for sigma in (0.1, 0.45, 1.0):
        cov = sigma ** 2 * np.eye(4)
        want = [_kl_closed_form(a, cov, b, cov) for a, b in zip(mu_p, mu_q)]
        got = losses.gaussian_kl(jnp.float32(mu_p), jnp.float32(mu_q), sigma)
        np.testing.assert_allclose(np.asarray(got), want, rtol=1e-5)


def _actor_terms(use_prior=1.0, succ_valid=(1.0, 1.0, 0.0)):
    """-mean Q = -2; L_reg = mean(.04, .16) / (2 * .25) = .2; L_succ over the 2 valid rows =
    mean(.01, .09) / .5 = .1 (the invalid row's KL is 8); alpha 2, beta 3."""
    return losses.actor_loss(
        jnp.array([1.0, 3.0]), jnp.array([[0.0, 0, 0, 0], [0.5, 0, 0, 0]]), 0.5,
        jnp.array([[0.2, 0, 0, 0], [0.5, 0.4, 0, 0]]),
        jnp.array([[0.0] * 4, [0.0] * 4, [1.0] * 4]),
        jnp.array([[0.1, 0, 0, 0], [0.3, 0, 0, 0], [0.0] * 4]), jnp.array(succ_valid),
        2.0, 3.0, use_prior)


def test_actor_loss_is_minus_q_plus_alpha_l_succ_plus_beta_l_reg():
    total, m = _actor_terms()
    got = [float(total), float(m["actor_q"]), float(m["l_reg"]), float(m["l_succ"])]
    np.testing.assert_allclose(got, [-2 + 2 * 0.1 + 3 * 0.2, 2, 0.2, 0.1], rtol=1e-6)


def test_actor_loss_l_reg_is_zero_without_a_prior():
    total, m = _actor_terms(use_prior=0.0)
    assert float(m["l_reg"]) == 0.0
    np.testing.assert_allclose(float(total), -2 + 2 * 0.1, rtol=1e-6)


def test_actor_loss_l_succ_is_zero_and_gradient_free_when_no_success_row_is_valid():
    total, m = _actor_terms(succ_valid=(0.0, 0.0, 0.0))
    assert float(m["l_succ"]) == 0.0
    np.testing.assert_allclose(float(total), -2 + 3 * 0.2, rtol=1e-6)
    g = jax.grad(lambda s: losses.actor_loss(jnp.zeros(2), jnp.zeros((2, 4)), 0.5,
                                             jnp.zeros((2, 4)), s, jnp.ones((3, 4)),
                                             jnp.zeros(3), 1.0, 1.0, 1.0)[0])
    assert np.all(np.asarray(g(jnp.zeros((3, 4)))) == 0)


def test_shaped_reward_is_lambda_success_plus_gamma_next_value_minus_value():
    r = losses.shaped_reward(jnp.array([0.0, 1.0, 1.0]), jnp.array([-2.0, -0.5, 3.0]),
                             jnp.array([-1.0, 0.0, 2.0]), 100.0, 0.9)
    np.testing.assert_allclose(np.asarray(r), [0 - 0.9 + 2, 100 + 0 + 0.5, 100 + 1.8 - 3],
                               rtol=1e-6)
    # potential-based: a closed loop of states earns (gamma - 1) * the sum of its potentials,
    # so at gamma 1 no reward cycle is free
    v = jnp.array([-3.0, -1.0, -2.0])
    assert abs(float(losses.shaped_reward(0.0, v, jnp.roll(v, -1), 100.0, 1.0).sum())) < 1e-6


def test_sample_clipped_noise_is_clipped_at_c_and_actions_stay_in_bounds():
    key = jax.random.key(3)
    wide = np.asarray(losses.sample_clipped(key, jnp.zeros((2000, 4)), 1.0, 0.3))
    assert np.abs(wide).max() == pytest.approx(0.3) and np.mean(np.abs(wide) >= 0.2999) > 0.5
    narrow = np.asarray(losses.sample_clipped(key, jnp.zeros((2000, 4)), 0.05, 0.3))
    assert narrow.std() == pytest.approx(0.05, rel=0.05)  # sigma scales the noise
    edge = np.asarray(losses.sample_clipped(key, jnp.full((2000, 4), 0.9), 1.0, 0.3))
    assert edge.max() == 1.0 and edge.min() == pytest.approx(0.6)


def test_sample_clipped_without_a_clip_draws_the_full_gaussian_as_drqv2_acts():
    a = np.asarray(losses.sample_clipped(jax.random.key(4), jnp.zeros((4000, 4)), 0.2, None))
    assert a.std() == pytest.approx(0.2, rel=0.05) and np.abs(a).max() > 0.6


def test_sample_clipped_passes_the_gradient_through_the_action_bound_like_drqv2():
    mu = jnp.full((64, 4), 0.95)
    a = losses.sample_clipped(jax.random.key(0), mu, 1.0, 0.3)
    assert np.any(np.asarray(a) == 1.0)  # some samples are clamped
    g = jax.grad(lambda m: losses.sample_clipped(jax.random.key(0), m, 1.0, 0.3).sum())(mu)
    np.testing.assert_array_equal(np.asarray(g), 1.0)


def test_linear_std_goes_from_init_to_final_over_duration_then_stays():
    got = [float(losses.linear_std(s, 1.0, 0.1, 100)) for s in (0, 25, 100, 1000)]
    np.testing.assert_allclose(got, [1.0, 1 - 0.25 * 0.9, 0.1, 0.1], rtol=1e-6)


# ---- which parameters each loss of agent.update moves ----

CFG = AgentConfig(hidden_dim=32, feature_dim=8, batch_size=8)
STD = 0.4


@functools.cache
def _setup(pixels):
    """Tiny agent (pixels: 16x16x9, a 32-feature encoder) with plain SGD, so a step is
    -lr * gradient; its target critic differs from its critic."""
    nets = Networks(CFG, pixels, ACTION_SIZE)
    nets.optimizer = optax.inject_hyperparams(optax.sgd)(learning_rate=1e-2)
    hp = HParams.from_config(CFG).replace(lr=jnp.float32(1e-2))
    ex = jnp.zeros((16, 16, 9), jnp.uint8) if pixels else jnp.zeros(39)
    agent = nets.init(jax.random.key(0), ex, hp)
    agent = agent.replace(critic_target=nets.init(jax.random.key(1), ex, hp).critic)
    step = jax.jit(lambda ag, hp, b, s, k, use_prior: update(nets, ag, hp, b, s, k, STD, use_prior))
    return nets, hp, agent, step


def _data(pixels, seed=0, b=8):
    ks = jax.random.split(jax.random.key(seed), 8)
    if pixels:
        ob = lambda k: jax.random.randint(k, (b, 16, 16, 9), 0, 256).astype(jnp.uint8)  # noqa: E731
    else:
        ob = lambda k: jax.random.normal(k, (b, 39))  # noqa: E731
    act = lambda k: jax.random.uniform(k, (b, 4), minval=-1, maxval=1)  # noqa: E731
    valid = jnp.ones(b).at[-2:].set(0.0)
    batch = {"obs": ob(ks[0]), "next_obs": ob(ks[1]), "action": act(ks[2]),
             "prior_action": act(ks[3]), "discount": jnp.full(b, 0.99 ** 3), "valid": valid,
             "return": jax.random.normal(ks[4], (b,)).at[-1].set(1e6)}  # an invalid row's huge y
    succ = {"obs": ob(ks[5]), "action": act(ks[6]), "valid": jnp.ones(b).at[0].set(0.0)}
    return batch, succ


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


@pytest.mark.parametrize("pixels", [False, True], ids=["state", "pixels"])
def test_prior_and_success_terms_move_only_the_actor_not_the_critic_or_encoder(pixels):
    nets, hp, agent, step = _setup(pixels)
    batch, succ = _data(pixels)
    key = jax.random.key(5)
    base, _ = step(agent, hp, batch, succ, key, 1.0)
    # everything only the actor loss reads: prior actions, success actions, alpha, beta
    batch2 = batch | {"prior_action": -batch["prior_action"]}
    succ2 = succ | {"action": -succ["action"]}
    other, _ = step(agent, hp.replace(alpha=jnp.float32(3.0), beta=jnp.float32(0.5)), batch2,
                    succ2, key, 1.0)
    for tree in ("encoder", "critic", "critic_target"):
        assert _same(getattr(base, tree), getattr(other, tree)), tree
    assert not _same(base.actor, other.actor)
    assert not _same(base.critic, agent.critic)
    if pixels:
        assert not _same(base.encoder, agent.encoder)  # the critic loss trains the encoder


def _reference_step(nets, hp, agent, batch, succ, key, use_prior):
    """`update` rebuilt from `losses`: the encoder and critic step on the critic loss alone,
    then the actor on the actor loss alone, on detached features, at the new critic."""
    k1, k2, k3, k_next, k_pi = jax.random.split(key, 5)
    obs, nxt, s_obs, clip = batch["obs"], batch["next_obs"], succ["obs"], nets.cfg.std_clip
    if nets.pixels:
        obs, nxt, s_obs = random_shift(k1, obs), random_shift(k2, nxt), random_shift(k3, s_obs)
    h_next, h_succ = nets.encode(agent.encoder, nxt), nets.encode(agent.encoder, s_obs)
    a_next = losses.sample_clipped(k_next, nets.actor.apply(agent.actor, h_next), STD, clip)
    y = losses.nstep_target(batch["return"], batch["discount"],
                            *nets.critic.apply(agent.critic_target, h_next, a_next))

    def lc(enc, c):
        q1, q2 = nets.critic.apply(c, nets.encode(enc, obs), batch["action"])
        return losses.critic_loss(q1, q2, y, batch["valid"])

    sgd = lambda p, g: jax.tree.map(lambda x, d: x - hp.lr * d, p, g)  # noqa: E731
    g_enc, g_critic = jax.grad(lc, argnums=(0, 1))(agent.encoder, agent.critic)
    critic, h = sgd(agent.critic, g_critic), nets.encode(agent.encoder, obs)

    def la(actor):
        mu = nets.actor.apply(actor, h)
        q = jnp.minimum(*nets.critic.apply(critic, h, losses.sample_clipped(k_pi, mu, STD, clip)))
        return losses.actor_loss(q, mu, STD, batch["prior_action"], nets.actor.apply(actor, h_succ),
                                 succ["action"], succ["valid"], hp.alpha, hp.beta, use_prior)[0]

    actor = sgd(agent.actor, jax.grad(la)(agent.actor))
    return sgd(agent.encoder, g_enc), critic, actor, y.mean()


@pytest.mark.parametrize("pixels", [False, True], ids=["state", "pixels"])
def test_encoder_critic_and_actor_each_step_on_their_own_loss_only(pixels):
    nets, hp, agent, step = _setup(pixels)
    hp = hp.replace(alpha=jnp.float32(0.5), beta=jnp.float32(2.0))
    batch, succ = _data(pixels, seed=1)
    key = jax.random.key(7)
    new, m = step(agent, hp, batch, succ, key, 1.0)
    enc, critic, actor, target_mean = jax.jit(functools.partial(_reference_step, nets))(
        hp, agent, batch, succ, key, 1.0)
    close = lambda a, b: jax.tree.map(  # noqa: E731
        lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-4, atol=1e-6), a, b)
    close(new.encoder, enc)  # the critic loss alone: no actor-loss gradient in the encoder
    close(new.critic, critic)  # nor in the critic
    close(new.actor, actor)  # no critic-loss gradient in the actor
    np.testing.assert_allclose(float(m["target_q"]), float(target_mean), rtol=1e-5)


def test_target_critic_moves_only_by_the_ema_with_tau():
    nets, hp, agent, step = _setup(False)
    batch, succ = _data(False)
    key = jax.random.key(5)
    new, _ = step(agent, hp.replace(tau=jnp.float32(0.25)), batch, succ, key, 1.0)
    jax.tree.map(lambda t, c, old: np.testing.assert_allclose(t, 0.25 * c + 0.75 * old, rtol=1e-5,
                                                              atol=1e-7),
                 new.critic_target, new.critic, agent.critic_target)
    frozen, _ = step(agent, hp.replace(tau=jnp.float32(0.0)), batch, succ, key, 1.0)
    assert _same(frozen.critic_target, agent.critic_target)  # no gradient reaches it
    assert not _same(frozen.critic, agent.critic)


def test_target_std_sets_the_td_target_noise_and_zero_bootstraps_at_the_mean_action():
    nets, hp, agent, _ = _setup(False)
    batch, succ = _data(False, seed=2)
    batch = batch | {"return": batch["return"].at[-1].set(0.0)}  # the mean sees Q's noise
    h_next = batch["next_obs"]  # state obs: the encoder is the identity

    def target_mean(target_std, key):
        n = Networks(dataclasses.replace(CFG, target_std=target_std), False, ACTION_SIZE)
        n.optimizer = nets.optimizer
        _, m = jax.jit(lambda k: update(n, agent, hp, batch, succ, k, STD, 1.0))(key)
        return float(m["target_q"])

    mu_next = nets.actor.apply(agent.actor, h_next)
    y0 = losses.nstep_target(batch["return"], batch["discount"],
                             *nets.critic.apply(agent.critic_target, h_next, mu_next))
    # std 0: the same target whatever the key, the target critics at the actor's mean
    for k in (3, 4):
        np.testing.assert_allclose(target_mean(0.0, jax.random.key(k)), float(y0.mean()),
                                   rtol=1e-5)
    # None: the exploration std (noise, so the key matters), as DrQ-v2
    assert target_mean(None, jax.random.key(3)) != target_mean(None, jax.random.key(4))
