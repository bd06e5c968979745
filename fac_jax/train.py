"""`make_train(config)`: the whole FAC run as pure functions (PureJaxRL style).

    trainer = make_train(cfg)                      # or: init, iterate, evaluate = make_train(cfg)
    ts = trainer.init(jax.random.key(0))           # TrainState: agent, envs, buffers, priors
    ts, metrics = jax.jit(trainer.iterate, static_argnums=1)(ts, 100)  # 100 iterations of all envs

    grid = make_train(cfg, runs=8)                 # 8 runs (seeds x float hyper-parameters)
    ts = jax.jit(grid.init)(jax.random.split(jax.random.key(0), 8), hparams)  # batched

One iteration is four named stages: `act` (prior, actor, Q-filter, seed and warm-up actions),
the env step, `reward` (Eq. 4: lambda*M_R + gamma*M_V(s') - M_V(s), or the dense/success
reward of the baselines), `store` (replay, success staging, prior carry, counters) and `learn`
(`utd * num_envs` gradient updates). `init` takes optional `HParams` and prior params, so
one program trains a grid of seeds and float hyper-parameters (`runs=R`: the functions are
batched over the runs, their env resets taken across runs)."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

import mjx_envs
import priors
from mjx_envs.vec import any_over_copies
from fac_jax import buffers, losses
from fac_jax.agent import AgentState, HParams, Networks, update
from fac_jax.config import TrainConfig, resolve
from fac_jax.warmup import collect_prior_demos, pretrain_actor

__all__ = ["Setup", "Sizes", "TrainState", "Trainer", "make_train", "run_memory_bytes"]


@struct.dataclass
class TrainState:
    agent: AgentState
    hparams: HParams
    env_state: Any
    prior_carry: Any
    policy_prior: priors.PolicyPrior
    value_prior: priors.ValuePrior
    success_prior: priors.SuccessPrior
    replay: buffers.Replay
    success_buffer: buffers.SuccessBuffer
    t_in_ep: jax.Array      # [E] agent steps into the running episode
    episodes: jax.Array     # finished episodes, all envs
    agent_steps: jax.Array  # per env
    key: jax.Array


@dataclasses.dataclass(frozen=True)
class Sizes:
    """A run's derived sizes, fixed when `make_train` is called."""
    episode_steps: int          # agent steps per episode
    frames_per_iteration: int   # num_envs * action_repeat
    updates_per_iteration: int  # utd * num_envs
    capacity: int               # replay rows per env
    success_stack: int          # frames the success buffer re-stacks (pixels), else 1

    @classmethod
    def of(cls, cfg: TrainConfig, venv) -> "Sizes":
        per_iter = cfg.num_envs * cfg.action_repeat
        # never allocate (or checkpoint) more rows than the run can write; the host loop may
        # go one iteration per evaluation interval past cfg.frames
        run_iters = -(-cfg.frames // per_iter) + -(-cfg.frames // cfg.eval_every_frames) + 1
        capacity = min(cfg.replay_size // cfg.num_envs,
                       max(run_iters, cfg.agent.nstep + cfg.frame_stack + 2))
        return cls(episode_steps=venv.episode_steps, frames_per_iteration=per_iter,
                   updates_per_iteration=int(round(cfg.agent.utd * cfg.num_envs)),
                   capacity=capacity,
                   success_stack=cfg.frame_stack if cfg.obs_type == "pixels" else 1)


@dataclasses.dataclass(frozen=True)
class Setup:
    """What every stage reads and none changes: the config, networks, envs, the config's
    priors (their params are replaced per run in `TrainState`) and sizes."""
    cfg: TrainConfig
    nets: Networks
    venv: Any      # mjx_envs.BatchedEnv of cfg.num_envs envs
    eval_env: Any  # the same of cfg.eval_episodes envs
    priors: dict   # {"policy", "value", "success"}
    sizes: Sizes
    task_id: int   # the prior input's task index

    @property
    def pixels(self) -> bool:
        return self.cfg.obs_type == "pixels"

    def prior_in(self, state39, success=None, obs=None) -> priors.PriorInput:
        """The priors' input: the 39-float state, the env's success and, on a pixels run, the
        observation `obs` (a frame stack) as pixels."""
        return priors.prior_input(state39, self.task_id, env_success=success,
                                  pixels=obs if self.pixels else None)


@dataclasses.dataclass(frozen=True)
class Trainer:
    """`make_train`'s result: `init(key, hparams=None, prior_params=None) -> TrainState`,
    `iterate(ts, num_iterations) -> (ts, metrics)`, `evaluate(ts, key) -> metrics`; unpacks as
    `init, iterate, evaluate`."""
    init: Callable
    iterate: Callable
    evaluate: Callable
    setup: Setup

    @property
    def frames_per_iteration(self) -> int:
        return self.setup.sizes.frames_per_iteration

    def __iter__(self):
        return iter((self.init, self.iterate, self.evaluate))


def make_train(cfg: TrainConfig, runs: int | None = None, *, envs=None,
               lazy_resets: bool = True) -> Trainer:
    """The run of `cfg` as pure functions: see `Trainer`. The config is checked and its
    priors built first (`fac_jax.config.resolve`: a ValueError names a bad field before
    anything is built); anything but a TrainConfig is a TypeError.

    `runs=None`: one run's functions, unbatched, to compose with your own transforms (a vmap
    of them resets envs on every step: lax.cond under vmap becomes a select).
    `runs=R` (1 included, as a sweep runs one run): the functions are batched over a leading
    axis of R runs on one device: `init(keys[R], hparams[R]=None, prior_params[R]=None)`,
    `iterate(ts, num_iterations)`, `evaluate(ts, keys[R])`. All runs' envs are one batch of
    worlds (one Warp contact buffer, one render call); env resets and the learning stage's
    condition are taken across runs, so they stay conds (`lazy_resets=False`: resets on every
    step, a benchmark's comparison).

    `envs`: optional (train_env, eval_env) `BatchedEnv`s with batch sizes `num_envs`,
    `eval_episodes`, e.g. a host env (one run: `runs=None`); default:
    `mjx_envs.make_vec` of the task."""
    if not isinstance(cfg, TrainConfig):
        raise TypeError(f"make_train takes a fac_jax.config.TrainConfig, got "
                        f"{type(cfg).__name__}")
    built = resolve(cfg)
    if runs is not None and runs < 1:
        raise ValueError(f"runs must be >= 1 (or None: one unbatched run), got {runs}")
    if envs is not None and runs is not None:
        raise ValueError(f"runs={runs} with given envs: they hold one run's envs (a host env "
                         "cannot be vmapped); pass runs=None, or no envs and make_train builds "
                         "all runs' worlds")
    venv, eval_env = (_envs(cfg, runs, lazy_resets) if envs is None
                      else _check_envs(cfg, envs))
    nets = Networks(cfg.agent, cfg.obs_type == "pixels", venv.action_size,
                    vmapped_runs=runs is not None)
    su = Setup(cfg=cfg, nets=nets, venv=venv, eval_env=eval_env, priors=built,
               sizes=Sizes.of(cfg, venv), task_id=venv.task_id)

    def init(key, hparams: HParams | None = None, prior_params: dict | None = None):
        return init_state(su, key, hparams, prior_params)

    def iterate(ts: TrainState, num_iterations: int):
        """num_iterations of all envs as one lax.scan -> (ts, per-iteration metrics)."""
        return jax.lax.scan(lambda t, _: iteration(su, t), ts, None, length=num_iterations)

    def evaluate_(ts: TrainState, key):
        return evaluate(su, ts, key)

    if runs is None:
        return Trainer(init=init, iterate=iterate, evaluate=evaluate_, setup=su)
    return Trainer(init=jax.vmap(init),
                   iterate=lambda ts, n: jax.vmap(lambda t: iterate(t, n))(ts),
                   evaluate=jax.vmap(evaluate_), setup=su)


def _envs(cfg: TrainConfig, runs: int | None, lazy_resets: bool):
    kw = dict(obs_type=cfg.obs_type, impl=cfg.impl, action_repeat=cfg.action_repeat,
              frame_stack=cfg.frame_stack, lazy_reset=runs is None or lazy_resets)
    return tuple(mjx_envs.make_vec(cfg.task, n, max_worlds=n * (runs or 1), **kw)
                 for n in (cfg.num_envs, cfg.eval_episodes))


def _check_envs(cfg: TrainConfig, envs):
    venv, eval_env = envs
    if (venv.num_envs, eval_env.num_envs) != (cfg.num_envs, cfg.eval_episodes):
        raise ValueError(f"envs hold {venv.num_envs} / {eval_env.num_envs} envs; the config "
                         f"asks {cfg.num_envs} (num_envs) / {cfg.eval_episodes} "
                         "(eval_episodes)")
    for e in (venv, eval_env):
        if (e.action_repeat, e.obs_type) != (cfg.action_repeat, cfg.obs_type):
            raise ValueError(f"envs have action_repeat {e.action_repeat}, obs "
                             f"{e.obs_type!r}; the config asks {cfg.action_repeat}, "
                             f"{cfg.obs_type!r}")
    return venv, eval_env


def init_state(su: Setup, key, hparams: HParams | None = None,
               prior_params: dict | None = None) -> TrainState:
    """A run's first TrainState. `prior_params`: {"policy", "value", "success"} -> params
    replacing those of the config's priors (same tree structure: another run's rates)."""
    cfg, a, venv = su.cfg, su.cfg.agent, su.venv
    hp = HParams.from_config(a) if hparams is None else hparams
    pri = dict(su.priors)
    for name, params in (prior_params or {}).items():
        pri[name] = pri[name].replace(params=params)
    k_agent, k_env, key = jax.random.split(key, 3)
    env_state = venv.reset(k_env)
    agent = su.nets.init(k_agent, env_state.obs[0], hp)
    if a.pretrain_demos > 0:
        k_demo, k_bc, key = jax.random.split(key, 3)
        demos = collect_prior_demos(venv, pri["policy"], k_demo, a.pretrain_rounds)
        agent, _ = pretrain_actor(su.nets, agent, demos, a.pretrain_demos, a.pretrain_steps,
                                  a.lr, k_bc)
        env_state = venv.reset(k_env)  # a stateful (host) env moved on during the demos
    n, steps = cfg.num_envs, su.sizes.episode_steps
    obs0 = env_state.obs[0]
    return TrainState(
        agent=agent, hparams=hp, env_state=env_state,
        prior_carry=priors.init_carry(pri["policy"], su.prior_in(venv.state_obs(env_state))),
        policy_prior=pri["policy"], value_prior=pri["value"], success_prior=pri["success"],
        replay=buffers.replay_init(n, su.sizes.capacity, obs0, su.pixels, steps),
        success_buffer=buffers.success_init(cfg.success_buffer_episodes, n, steps, obs0,
                                            su.sizes.success_stack),
        t_in_ep=jnp.zeros(n, jnp.int32), episodes=jnp.int32(0), agent_steps=jnp.int32(0),
        key=key)


def exploration_std(a, agent_steps):
    """DrQ-v2's linear exploration-noise schedule (or the real-robot constant std)."""
    if a.constant_std is not None:
        return jnp.float32(a.constant_std)
    return losses.linear_std(agent_steps, a.std_init, a.std_final, a.std_steps)


def act(su: Setup, ts: TrainState, inp, std, keys):
    """The action of every env: the actor's mean plus unclipped N(0, std^2) noise (DrQ-v2's
    `act`; clipped at std_clip with `clip_behaviour_noise`), replaced by the prior's where the
    Q-filter prefers it (real-robot option), by uniform noise during the seed frames and by
    the prior during warm-up episodes. -> (action, prior action, new prior carry)."""
    cfg, a, s = su.cfg, su.cfg.agent, ts.env_state
    k_prior, k_act, k_rand = keys
    with jax.named_scope("priors"):
        prior_a, carry = priors.act(ts.policy_prior, inp, ts.prior_carry, k_prior)
    h = su.nets.features(ts.agent, s.obs)  # encoded once for the actor and the Q-filter
    # behaviour noise unclipped, as DrQ-v2 acts, unless the option asks the update's clip
    clip = a.std_clip if a.clip_behaviour_noise else None
    action = losses.sample_clipped(k_act, su.nets.mean_action(ts.agent, s.obs, h), std, clip)
    if a.q_filter and su.priors["policy"].active:
        better = su.nets.min_q(ts.agent, h, prior_a) > su.nets.min_q(ts.agent, h, action)
        action = jnp.where(better[:, None], prior_a, action)
    random_a = jax.random.uniform(k_rand, action.shape, minval=-1.0, maxval=1.0)
    frames = ts.agent_steps * su.sizes.frames_per_iteration
    action = jnp.where(frames < cfg.seed_frames, random_a, action)
    if cfg.warmup_prior_episodes > 0:
        # the first N episodes of all envs: env i's while fewer than N - i have ended. A run's
        # envs end their episodes together (one horizon), so N = 10 of 16 envs is envs 0-9's
        # first episode, N = 16 every env's first
        env = jnp.arange(action.shape[0])
        warm = ts.episodes + env < cfg.warmup_prior_episodes
        action = jnp.where(warm[:, None], prior_a, action)
    return action, prior_a, carry


def reward(su: Setup, ts: TrainState, inp, ns, key):
    """The stored reward of a transition into `ns`: FAC's Eq. 4 (success prior M_R, value
    prior M_V shaping), the success reward alone, or the env's dense reward.
    -> (reward, M_R, terms): terms are the reward's parts, logged per iteration
    (`r_success` lambda*M_R, `r_shaping` gamma*M_V(s') - M_V(s), `env_reward` the dense
    reward, for reference whichever reward is stored)."""
    hp = ts.hparams
    # the step's last observation, before any auto-reset: its state and the run's observation
    next39, next_obs = su.venv.final_state_obs(ns), ns.info["final_obs"]
    with jax.named_scope("priors"):
        m_r = priors.success(ts.success_prior, su.prior_in(next39, ns.metrics["success"]), key)
    zero = jnp.zeros_like(ns.reward)
    terms = {"r_success": zero, "r_shaping": zero, "env_reward": ns.reward}
    if su.cfg.agent.reward == "fac":
        with jax.named_scope("priors"):
            v_s = priors.value(ts.value_prior, inp)
            v_next = priors.value(ts.value_prior, su.prior_in(next39, obs=next_obs))
        terms |= {"r_success": hp.lam * m_r, "r_shaping": hp.gamma * v_next - v_s}
        return losses.shaped_reward(m_r, v_s, v_next, hp.lam, hp.gamma), m_r, terms
    if su.cfg.agent.reward == "success":
        return hp.lam * m_r, m_r, terms | {"r_success": hp.lam * m_r}
    return ns.reward, m_r, terms


def store(su: Setup, ts: TrainState, ns, action, r, prior_a, m_r, carry, key) -> TrainState:
    """The transition into the replay and the success staging (an episode is judged on its
    final state, as a success detector reads the outcome); the prior's carry reset where an
    episode ended; counters advanced."""
    s, last = ts.env_state, ns.done > 0
    replay = buffers.replay_add(ts.replay, s.obs, action, r, prior_a, last, ts.t_in_ep,
                                ns.info["final_obs"], su.pixels, ns.metrics["success"])
    sbuf = ts.success_buffer
    if su.cfg.agent.use_success_buffer:
        sbuf = buffers.success_stage(sbuf, s.obs, action, ts.t_in_ep, last, m_r,
                                     su.cfg.agent.success_buffer_rule)
    carry = priors.reset_carry(ts.policy_prior, carry, su.prior_in(su.venv.state_obs(ns)),
                               ns.done)
    return ts.replace(env_state=ns, prior_carry=carry, replay=replay, success_buffer=sbuf,
                      t_in_ep=jnp.where(last, 0, ts.t_in_ep + 1),
                      episodes=ts.episodes + last.sum().astype(jnp.int32),
                      agent_steps=ts.agent_steps + 1, key=key)


def learn(su: Setup, ts: TrainState, ready, std, key):
    """`updates_per_iteration` gradient updates (Eqs. 5-7, `agent.update`) when `ready`, else
    none (zeros as metrics). -> (ts, the last update's metrics)."""
    a = su.cfg.agent
    use_prior = float(su.priors["policy"].active)

    def one(i, carry):
        agent, _ = carry
        k1, k2, k3 = jax.random.split(jax.random.fold_in(key, i), 3)
        with jax.named_scope("sample"):
            batch = buffers.replay_sample(ts.replay, k1, a.batch_size, a.nstep,
                                          ts.hparams.gamma, su.cfg.frame_stack, su.pixels)
            succ = buffers.success_sample(ts.success_buffer, k2, a.batch_size,
                                          su.sizes.success_stack)
        if not a.use_success_buffer:
            succ = succ | {"valid": jnp.zeros(a.batch_size)}
        return update(su.nets, agent, ts.hparams, batch, succ, k3, std, use_prior)

    def do_updates(ts):
        zeros = _zeros(jax.eval_shape(lambda: one(0, (ts.agent, None))[1]))
        agent, m = jax.lax.fori_loop(0, su.sizes.updates_per_iteration, one,
                                     (ts.agent, zeros))
        return ts.replace(agent=agent), m

    def skip(ts):
        return ts, _zeros(jax.eval_shape(do_updates, ts)[1])

    # the runs of one program share frames, seed frames and replay size, so `ready` is the
    # same in all; taken across them it stays unbatched and the cond a cond (a batched
    # predicate makes it a select that computes every seed-frame iteration's updates)
    ready = any_over_copies(ready)
    return jax.lax.cond(ready, do_updates, skip, ts)


def _zeros(shapes):
    return jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), shapes)


def iteration(su: Setup, ts: TrainState):
    """One agent step of every env, then the learning stage. -> (ts, metrics)."""
    cfg = su.cfg
    key, k_prior, k_act, k_rand, k_succ, k_upd = jax.random.split(ts.key, 6)
    s = ts.env_state
    frames = ts.agent_steps * su.sizes.frames_per_iteration
    std = exploration_std(cfg.agent, ts.agent_steps * cfg.num_envs)
    inp = su.prior_in(su.venv.state_obs(s), obs=s.obs)
    # named scopes: a profile's split of an iteration (fac_jax.trace)
    with jax.named_scope("act"):
        action, prior_a, carry = act(su, ts, inp, std, (k_prior, k_act, k_rand))
    with jax.named_scope("env"):
        ns = su.venv.step(s, action)
    with jax.named_scope("reward"):
        r, m_r, terms = reward(su, ts, inp, ns, k_succ)
    with jax.named_scope("store"):
        ts = store(su, ts, ns, action, r, prior_a, m_r, carry, key)
    ready = ((frames + su.sizes.frames_per_iteration >= cfg.seed_frames)
             & (ts.replay.size > cfg.agent.nstep + cfg.frame_stack))
    with jax.named_scope("learn"):
        ts, upd_metrics = learn(su, ts, ready, std, k_upd)
    last = ns.done > 0
    return ts, upd_metrics | jax.tree.map(jnp.mean, terms) | {
        "reward": r.mean(), "prior_success": m_r.mean(), "std": std,
        "episodes_done": last.sum(), "episode_success": jnp.sum(ns.info["episode_success"] * last),
        "episode_return": jnp.sum(ns.info["episode_return"] * last),
        "diverged": ns.metrics["diverged"].sum(), "success_buffer": ts.success_buffer.count,
        "success_buffer_fill": buffers.success_fill(ts.success_buffer),
        "updated": ready.astype(jnp.float32)}


def evaluate(su: Setup, ts: TrainState, key):
    """cfg.eval_episodes episodes with the actor's mean action: success at any step."""
    env, n = su.eval_env, su.cfg.eval_episodes

    def body(c, _):
        s, won, ret = c
        s = env.step(s, su.nets.mean_action(ts.agent, s.obs))
        return (s, jnp.maximum(won, s.metrics["success"]), ret + s.reward), None

    init_c = (env.reset(key), jnp.zeros(n), jnp.zeros(n))
    (_, won, ret), _ = jax.lax.scan(body, init_c, None, length=env.episode_steps)
    return {"eval_success_rate": won.mean(), "eval_return": ret.mean()}


def run_memory_bytes(cfg: TrainConfig) -> dict:
    """Device memory one run needs, estimated before anything compiles: its TrainState exactly
    (shapes from `jax.eval_shape(init)`: replay frames stored once as uint8, the success
    buffer, networks, optimizer and env states) plus the update's working set, taken as 8
    float32 copies of a batch of observations (stacked obs, next obs, success-buffer obs,
    their augmentations and the first layers' activations and gradients)."""
    trainer = make_train(cfg)
    shapes = jax.eval_shape(trainer.init, jax.random.key(0))
    state = sum(int(np.prod(x.shape)) * x.dtype.itemsize for x in jax.tree.leaves(shapes)
                if hasattr(x, "dtype") and not jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key))
    obs = shapes.env_state.obs.shape[1:]  # one env's observation
    work = 8 * cfg.agent.batch_size * int(np.prod(obs)) * 4
    return {"state_bytes": state, "work_bytes": work, "total_bytes": state + work}
