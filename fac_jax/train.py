"""`make_train(config)`: the whole FAC run as pure functions (PureJaxRL style).

    init, run, evaluate = make_train(cfg)          # or fac_jax.make_train
    ts = init(jax.random.key(0))                   # TrainState: agent, envs, buffers, priors
    ts, metrics = jax.jit(run, static_argnums=1)(ts, 100)   # 100 iterations of all envs

One iteration: every env takes one agent step (action repeat inside the env), the transition
goes to the replay (reward: lambda*M_R + gamma*M_V(s') - M_V(s)) and to the success staging,
then `utd * num_envs` gradient updates. `init` takes optional `HParams`, so
`jax.vmap(init)(keys, hparams)` then `jax.vmap(run)` trains a grid of seeds and float
hyper-parameters as one program.
"""

from __future__ import annotations

from typing import Any

import jax
import numpy as np
import jax.numpy as jnp
from flax import struct

import mjx_envs
import priors
from fac_jax import buffers, losses
from fac_jax.agent import AgentState, HParams, Networks, update
from fac_jax.config import TrainConfig, validate
from fac_jax.warmup import collect_prior_demos, pretrain_actor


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


def build_priors(cfg: TrainConfig) -> dict:
    """The config's three priors by name: {"policy", "value", "success"}. Their `params` are
    pytree leaves (corruption and noise rates, value scale, weights), so runs whose prior
    specs differ only in numbers can share a program: pass each run's params to `init`."""
    return {"policy": priors.make_policy(cfg.prior.policy, cfg.task),
            "value": priors.make_value(cfg.prior.value, cfg.task),
            "success": priors.make_success(cfg.prior.success)}


def make_train(cfg: TrainConfig, num_runs: int = 1, vmapped: bool | None = None, envs=None):
    """-> (init(key, hparams=None), run(train_state, num_iterations), evaluate(ts, key)).

    `envs`: optional (train_env, eval_env) with `make_vec`'s interface and batch sizes
    (`num_envs`, `eval_episodes`), e.g. a host env; default: `mjx_envs.make_vec` of the task.

    `num_runs`: how many runs you will vmap `init`/`run`/`evaluate` over (seeds x float
    hyper-parameters) on one device. It sizes the Warp contact buffer, which all worlds of a
    program share, and for pixels the render context, which draws all runs' envs in one
    call. `vmapped` (default: num_runs > 1) makes env resets unconditional: lax.cond under
    vmap becomes a select, which Warp's batching rejects."""
    validate(cfg)
    if num_runs < 1:
        raise ValueError(f"num_runs must be >= 1, got {num_runs}")
    a = cfg.agent
    pixels = cfg.obs == "pixels"
    vmapped = num_runs > 1 if vmapped is None else vmapped
    batched = dict(obs=cfg.obs, impl=cfg.impl, action_repeat=cfg.action_repeat,
                   frame_stack=cfg.frame_stack, lazy_reset=not vmapped,
                   num_runs=num_runs)
    if envs is None:
        venv = mjx_envs.make_vec(cfg.task, cfg.num_envs, max_worlds=cfg.num_envs * num_runs,
                                 **batched)
        eval_env = mjx_envs.make_vec(cfg.task, cfg.eval_episodes,
                                     max_worlds=cfg.eval_episodes * num_runs, **batched)
    else:
        venv, eval_env = envs
        if (venv.num_envs, eval_env.num_envs) != (cfg.num_envs, cfg.eval_episodes):
            raise ValueError(f"envs hold {venv.num_envs} / {eval_env.num_envs} envs; the config "
                             f"asks {cfg.num_envs} (num_envs) / {cfg.eval_episodes} "
                             "(eval_episodes)")
        for e in (venv, eval_env):
            if (e.action_repeat, e.obs_mode) != (cfg.action_repeat, cfg.obs):
                raise ValueError(f"envs have action_repeat {e.action_repeat}, obs "
                                 f"{e.obs_mode!r}; the config asks {cfg.action_repeat}, "
                                 f"{cfg.obs!r}")
    nets = Networks(a, pixels, vmapped_runs=vmapped)
    tid = mjx_envs.task_id(cfg.task)
    n_env = cfg.num_envs
    horizon = -(-venv.horizon // cfg.action_repeat)  # agent steps per episode
    updates_per_iter = int(round(a.utd * n_env))
    frames_per_iter = n_env * cfg.action_repeat
    stack = cfg.frame_stack if pixels else 1  # the success buffer re-stacks pixel frames
    # never allocate (or checkpoint) more rows than the run can write; the runner may go
    # one iteration per evaluation interval past cfg.frames
    run_iters = -(-cfg.frames // frames_per_iter) + -(-cfg.frames // cfg.eval_every_frames) + 1
    capacity = min(cfg.replay_size // n_env, max(run_iters, a.nstep + cfg.frame_stack + 2))
    built = build_priors(cfg)
    policy_prior = built["policy"]
    use_prior = float(policy_prior.active)

    def state_obs(s):
        return s.info["state_obs"] if pixels else s.obs

    def final_state_obs(s):
        return s.info["final_state_obs"] if pixels else s.info["final_obs"]

    def prior_in(state39, success=None, frames=None):
        return priors.prior_input(state39, tid, env_success=success,
                                  pixels=frames if pixels else None)

    def init(key, hparams: HParams | None = None, prior_params: dict | None = None) -> TrainState:
        """`prior_params`: {"policy", "value", "success"} -> params replacing those of the
        config's priors (same tree structure; e.g. another run's `build_priors(...)`)."""
        hp = HParams.from_config(a) if hparams is None else hparams
        pri = dict(built)
        for name, params in (prior_params or {}).items():
            pri[name] = pri[name].replace(params=params)
        policy = pri["policy"]
        k_agent, k_env, key = jax.random.split(key, 3)
        env_state = venv.reset(k_env)
        agent = nets.init(k_agent, env_state.obs[0], hp)
        if a.pretrain_demos > 0:
            k_demo, k_bc, key = jax.random.split(key, 3)
            demos = collect_prior_demos(venv, policy, state_obs, tid, k_demo,
                                        a.pretrain_rounds)
            agent, _ = pretrain_actor(nets, agent, demos, a.pretrain_demos, a.pretrain_steps,
                                      a.lr, k_bc)
            env_state = venv.reset(k_env)  # a stateful (host) env moved on during the demos
        inp = prior_in(state_obs(env_state))
        return TrainState(
            agent=agent, hparams=hp, env_state=env_state,
            prior_carry=priors.init_carry(policy, inp), policy_prior=policy,
            value_prior=pri["value"], success_prior=pri["success"],
            replay=buffers.replay_init(n_env, capacity, env_state.obs[0], pixels, horizon),
            success_buffer=buffers.success_init(cfg.success_buffer_episodes, n_env, horizon,
                                                env_state.obs[0], stack),
            t_in_ep=jnp.zeros(n_env, jnp.int32), episodes=jnp.int32(0),
            agent_steps=jnp.int32(0), key=key)

    def std_at(steps):
        if a.constant_std is not None:
            return jnp.float32(a.constant_std)
        return losses.linear_std(steps, a.std_init, a.std_final, a.std_steps)

    def iteration(ts: TrainState, _):
        key, k_prior, k_act, k_rand, k_succ, k_upd = jax.random.split(ts.key, 6)
        s = ts.env_state
        frames = ts.agent_steps * frames_per_iter
        std = std_at(ts.agent_steps * n_env)
        inp = prior_in(state_obs(s), frames=s.obs)
        prior_a, carry = priors.act(ts.policy_prior, inp, ts.prior_carry, k_prior)
        h = nets.features(ts.agent, s.obs)  # encoded once for the actor and the Q-filter
        mu = nets.mean_action(ts.agent, s.obs, h)
        action = losses.sample_clipped(k_act, mu, std, a.std_clip)
        if a.q_filter and policy_prior.active:
            better = nets.min_q(ts.agent, h, prior_a) > nets.min_q(ts.agent, h, action)
            action = jnp.where(better[:, None], prior_a, action)
        random_a = jax.random.uniform(k_rand, action.shape, minval=-1.0, maxval=1.0)
        action = jnp.where(frames < cfg.seed_frames, random_a, action)
        if cfg.warmup_prior_episodes > 0:
            action = jnp.where(ts.episodes < cfg.warmup_prior_episodes, prior_a, action)

        ns = venv.step(s, action)
        last = ns.done > 0
        next39 = final_state_obs(ns)
        m_r = priors.success(ts.success_prior, prior_in(next39, ns.metrics["success"]), k_succ)
        if a.reward == "fac":
            v_s = priors.value(ts.value_prior, inp)
            v_next = priors.value(ts.value_prior, prior_in(next39, frames=ns.info["final_obs"]))
            reward = losses.shaped_reward(m_r, v_s, v_next, ts.hparams.lam, ts.hparams.gamma)
        elif a.reward == "success":
            reward = ts.hparams.lam * m_r
        else:
            reward = ns.reward
        next_obs = ns.info["final_obs"]
        replay = buffers.replay_add(ts.replay, s.obs, action, reward, prior_a, last,
                                    ts.t_in_ep, next_obs, pixels)
        sbuf = ts.success_buffer
        if a.use_success_buffer:
            # an episode is judged on its final state, as a success detector reads the outcome
            sbuf = buffers.success_stage(sbuf, s.obs, action, ts.t_in_ep, last, m_r)
        carry = priors.reset_carry(ts.policy_prior, carry, prior_in(state_obs(ns)), ns.done)
        ts = ts.replace(env_state=ns, prior_carry=carry, replay=replay, success_buffer=sbuf,
                        t_in_ep=jnp.where(last, 0, ts.t_in_ep + 1),
                        episodes=ts.episodes + last.sum().astype(jnp.int32),
                        agent_steps=ts.agent_steps + 1, key=key)

        def do_updates(ts):
            def one(i, carry):
                agent, _ = carry
                k = jax.random.fold_in(k_upd, i)
                k1, k2, k3 = jax.random.split(k, 3)
                batch = buffers.replay_sample(ts.replay, k1, a.batch_size, a.nstep,
                                              ts.hparams.gamma, cfg.frame_stack, pixels)
                succ = buffers.success_sample(ts.success_buffer, k2, a.batch_size, stack)
                if not a.use_success_buffer:
                    succ = succ | {"valid": jnp.zeros(a.batch_size)}
                return update(nets, agent, ts.hparams, batch, succ, k3, std, use_prior)

            init_m = jax.eval_shape(lambda: one(0, (ts.agent, None))[1])
            zeros = jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), init_m)
            agent, m = jax.lax.fori_loop(0, updates_per_iter, one, (ts.agent, zeros))
            return ts.replace(agent=agent), m

        def skip(ts):
            _, m = jax.eval_shape(do_updates, ts)
            return ts, jax.tree.map(lambda x: jnp.zeros(x.shape, x.dtype), m)

        ready = (frames + frames_per_iter >= cfg.seed_frames) & (ts.replay.size > a.nstep + cfg.frame_stack)
        ts, upd_metrics = jax.lax.cond(ready, do_updates, skip, ts)
        out = upd_metrics | {
            "reward": reward.mean(), "prior_success": m_r.mean(), "std": std,
            "episodes_done": last.sum(), "episode_success": jnp.sum(ns.info["episode_success"] * last),
            "episode_return": jnp.sum(ns.info["episode_return"] * last),
            "diverged": ns.metrics["diverged"].sum(), "success_buffer": ts.success_buffer.count,
            "updated": ready.astype(jnp.float32)}
        return ts, out

    def run(ts: TrainState, num_iterations: int):
        """num_iterations of all envs as one lax.scan -> (ts, per-iteration metrics)."""
        return jax.lax.scan(iteration, ts, None, length=num_iterations)

    def evaluate(ts: TrainState, key):
        """cfg.eval_episodes episodes with the actor's mean action: success at any step."""
        s = eval_env.reset(key)
        steps = -(-eval_env.horizon // cfg.action_repeat)

        def body(c, _):
            s, won, ret = c
            s = eval_env.step(s, nets.mean_action(ts.agent, s.obs))
            return (s, jnp.maximum(won, s.metrics["success"]), ret + s.reward), None

        init_c = (s, jnp.zeros(cfg.eval_episodes), jnp.zeros(cfg.eval_episodes))
        (s, won, ret), _ = jax.lax.scan(body, init_c, None, length=steps)
        return {"eval_success_rate": won.mean(), "eval_return": ret.mean()}

    run.frames_per_iteration = frames_per_iter
    return init, run, evaluate


def run_memory_bytes(cfg: TrainConfig) -> dict:
    """Device memory one run needs, estimated before anything compiles: its TrainState exactly
    (shapes from `jax.eval_shape(init)`: replay frames stored once as uint8, the success
    buffer, networks, optimizer and env states) plus the update's working set, taken as 8
    float32 copies of a batch of observations (stacked obs, next obs, success-buffer obs,
    their augmentations and the first layers' activations and gradients)."""
    init, _, _ = make_train(cfg)
    shapes = jax.eval_shape(init, jax.random.key(0))
    state = sum(int(np.prod(x.shape)) * x.dtype.itemsize for x in jax.tree.leaves(shapes)
                if hasattr(x, "dtype") and not jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key))
    obs = shapes.env_state.obs.shape[1:]  # one env's observation
    work = 8 * cfg.agent.batch_size * int(np.prod(obs)) * 4
    return {"state_bytes": state, "work_bytes": work, "total_bytes": state + work}
