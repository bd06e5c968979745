"""Why an evaluation fails while training episodes succeed: FAC runs (seeds vmapped, as in
`fac sweep`) probed at every evaluation point, one JSON line per run and point.

    python -m experiments.eval_probe --task drawer-close --seeds 2 --frames 50000 \\
        --set prior.policy='expert+discretize+uniform(0.5)' agent.kl_std=0.1 agent.hidden_dim=256

At each point, on the same reset states as the evaluation (`run_files.eval_key`):
- `success` and `return` of the actor's mean (the evaluation), and the success of
  mean + clip(N(0, s^2)) for each `--noise` s (is the failure a deterministic policy's,
  which noise rescues?);
- `stall`: the share of failed episodes whose hand moved < 1 cm over the last quarter;
- `q_mean`, `q_expert`: min Q at the mean and at the expert's action, and
  `critic_prefers_expert`, the share of states where the expert's is higher;
- `*_all` over every state of the mean's episodes, `*_stalled` over the stalled episodes'
  last quarter (`states_*` counts them): `q_mu` (min Q at the mean), `obj_to_goal` and
  `hand_to_obj` (m), `mu_xyz` and `expert_xyz` (norms of the xyz part), `cos_mu_expert`,
  `dq_toward_expert` (the critic's action gradient at the mean along the expert's xyz
  direction: > 0 means Q says move as the expert does), `q_line_{0,half,full}_minus_q_mean`
  (Q with the xyz part set to 0, half and all of the expert's, minus Q at the mean) and
  `dist_to_prior_mean` (to E[prior] = (1 - p) sign(expert) for expert+discretize+uniform(p)).
`--checkpoints` keeps each point's TrainState (`run_files.save_checkpoint`) to probe again.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import jax
import jax.numpy as jnp

from fac_jax import losses, run_files
from fac_jax.config import TrainConfig
from fac_jax.settings import FIELDS_HELP, add_set_argument, settle
from fac_jax.train import make_train
from priors.experts import expert_action


def make_probe(trainer, noises, prior_p):
    su = trainer.setup
    env, nets = su.eval_env, su.nets
    clip = su.cfg.agent.std_clip

    def terms(ts, s, mu):  # the critic and task progress at one step of the mean's episodes
        s39 = env.state_obs(s)
        h = nets.features(ts.agent, s.obs)
        exp_a = expert_action(s39, jnp.full(s39.shape[:-1], su.task_id))
        # the critic along the expert's xyz direction, the gripper held at the mean's
        line = [mu.at[:, :3].set(t * exp_a[:, :3]) for t in (0.0, 0.5, 1.0)]
        dq = jax.grad(lambda m: nets.min_q(ts.agent, h, m).sum())(mu)

        def dist(i, j):
            return jnp.linalg.norm(s39[:, i:i + 3] - s39[:, j:j + 3], axis=-1)

        return {"hand": s39[:, :3], "obj_to_goal": dist(4, 36), "hand_to_obj": dist(0, 4),
                "mu": mu, "expert": exp_a, "dq": dq,
                "q_mu": nets.min_q(ts.agent, h, mu), "q_exp": nets.min_q(ts.agent, h, exp_a),
                "q_line": jnp.stack([nets.min_q(ts.agent, h, x) for x in line], -1)}

    def rollout(ts, key, noise):
        """The evaluation's episodes (its resets) with mean + clipped N(0, noise^2) actions;
        -> (success at any step, return, per-step `terms` when noise is 0, else None)."""
        def body(c, k):
            s, won, ret = c
            mu = nets.mean_action(ts.agent, s.obs)
            step = terms(ts, s, mu) if noise == 0 else None
            s = env.step(s, losses.sample_clipped(k, mu, noise, clip))
            return (s, jnp.maximum(won, s.metrics["success"]), ret + s.reward), step

        keys = jax.random.split(jax.random.fold_in(key, 1), env.episode_steps)
        zeros = jnp.zeros(env.num_envs)
        (_, won, ret), tr = jax.lax.scan(body, (env.reset(key), zeros, zeros), keys)
        return won, ret, tr

    def probe(ts, key):
        out = {}
        for s in noises:
            out[f"success_noise_{s:g}"] = rollout(ts, key, s)[0].mean()
        won, ret, tr = rollout(ts, key, 0.0)
        q = tr["hand"].shape[0] // 4
        moved = jnp.linalg.norm(tr["hand"][-1] - tr["hand"][-q], axis=-1)
        failed = won < 1
        stalled = failed & (moved < 0.01)
        out |= {"success": won.mean(), "return": ret.mean(),
                "stall": stalled.sum() / jnp.maximum(failed.sum(), 1),
                "q_mean": tr["q_mu"].mean(), "q_expert": tr["q_exp"].mean(),
                "critic_prefers_expert": (tr["q_exp"] > tr["q_mu"]).mean()}
        # the same terms on all states, and on the stalled episodes' last quarter
        where = {"all": jnp.ones_like(tr["q_mu"], bool),
                 "stalled": jnp.zeros_like(tr["q_mu"], bool).at[-q:].set(stalled[None])}
        for name, w in where.items():
            out |= {f"{k}_{name}": v for k, v in _terms(tr, w, prior_p).items()}
        return out

    return probe


def _terms(tr, w, prior_p):
    """Means over the states where `w` (steps x envs): min Q at the mean; the object's
    distance to its goal and the hand's to the object (m); xyz norms of the actor's mean and the
    expert's action and their cosine; the critic's action gradient at the mean projected on
    the expert's xyz direction (> 0: Q says move as the expert does); Q along that direction
    (0, half and the full expert xyz) minus Q at the mean; distance to the prior's mean."""
    n = jnp.maximum(w.sum(), 1)
    mean = lambda x: jnp.sum(jnp.where(w, x, 0.0)) / n  # noqa: E731
    mu, ex = tr["mu"][..., :3], tr["expert"][..., :3]
    nm, ne = jnp.linalg.norm(mu, axis=-1), jnp.linalg.norm(ex, axis=-1)
    unit = ex / jnp.maximum(ne, 1e-6)[..., None]
    prior_mean = (1 - prior_p) * jnp.sign(tr["expert"])
    out = {"q_mu": mean(tr["q_mu"]), "obj_to_goal": mean(tr["obj_to_goal"]),
           "hand_to_obj": mean(tr["hand_to_obj"]), "mu_xyz": mean(nm), "expert_xyz": mean(ne),
           "cos_mu_expert": mean(jnp.sum(mu * unit, -1) / jnp.maximum(nm, 1e-6)),
           "dq_toward_expert": mean(jnp.sum(tr["dq"][..., :3] * unit, -1)),
           "dist_to_prior_mean": mean(jnp.linalg.norm(tr["mu"] - prior_mean, axis=-1))}
    for i, t in enumerate(("0", "half", "full")):
        out[f"q_line_{t}_minus_q_mean"] = mean(tr["q_line"][..., i] - tr["q_mu"])
    return out | {"states": w.sum()}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog="Config "
                                 "fields (default: frames 50000, evaluation every 5000): "
                                 + FIELDS_HELP)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=1, help="seeds first-seed .. +seeds-1")
    ap.add_argument("--noise", type=float, nargs="*", default=[0.1, 0.3])
    ap.add_argument("--prior-p", type=float, default=0.5,
                    help="the uniform corruption's p, for `dist_to_prior_mean`")
    add_set_argument(ap)
    ap.add_argument("--checkpoints", default=None, help="folder for each point's TrainState")
    args, rest = ap.parse_known_args(argv)
    n = args.seeds
    if n < 1 or args.first_seed < 0:
        ap.error("--seeds must be >= 1 and --first-seed >= 0")
    try:
        cfg = settle(TrainConfig(frames=50_000, eval_every_frames=5000), rest, args.set,
                     "python -m experiments.eval_probe")
        trainer = make_train(cfg, runs=n)  # checks the config before building anything
    except ValueError as e:
        ap.error(str(e))
    chunk, total = run_files.eval_schedule(trainer.setup.cfg, trainer.frames_per_iteration)
    init = jax.jit(trainer.init)
    iterate = jax.jit(lambda ts: trainer.iterate(ts, chunk))
    # the probe is one run's function of the trainer's setup: batched as make_train batches
    probe = jax.jit(jax.vmap(make_probe(trainer, args.noise, args.prior_p)))
    seeds = list(range(args.first_seed, args.first_seed + n))
    ts, t0 = init(jnp.stack([jax.random.key(s) for s in seeds])), time.perf_counter()
    for it in range(chunk, total + 1, chunk):
        ts, m = iterate(ts)
        p = probe(ts, jnp.stack([run_files.eval_key(s, it) for s in seeds]))
        for i, s in enumerate(seeds):
            done = m["episodes_done"][i].sum()
            row = {"seed": s, "frames": it * trainer.frames_per_iteration,
                   "wall_s": round(time.perf_counter() - t0, 1),
                   "train_success": float(m["episode_success"][i].sum() / max(done, 1)),
                   "std": float(m["std"][i][-1])}
            print(json.dumps(row | {k: round(float(v[i]), 4) for k, v in p.items()}), flush=True)
        if args.checkpoints:
            os.makedirs(args.checkpoints, exist_ok=True)
            run_files.save_checkpoint(os.path.join(args.checkpoints, f"it{it}.npz"), ts, it, 0.0)


if __name__ == "__main__":
    main()
