"""Training the `vip` value prior (its network and loading: `priors.learned`):
V(o, g) = -||phi(o) - phi(g)||, with phi trained by VIP's objective
(Ma et al., 2023, "VIP: Towards Universal Visual Reward and Representation via Value-Implicit
Pre-Training") on our own rollouts, since pre-trained VIP weights cannot be downloaded here:

    L(phi) = (1 - gamma) E[-V(o_0; g)] + log E[exp(-(r(o, g) + gamma V(o'; g) - V(o; g)))],

where (o_0, o, o', g) come from one successful episode as in VIP's data loader: a random
sub-episode [a, b] (a uniform, b uniform after it), o_0 its first observation, g its last, (o, o')
a consecutive pair inside it; r = 0 at the goal, else -1 (so -1 on every sampled pair). Goals
inside the episode, not only its end, make phi order every state along it: with the episode's
end as the only goal, a phi trained on the paper's eight tasks ranked drawer-open's held-out
episodes backwards (Spearman -0.14, docs/results.md).
The goal at use time is the mean embedding of the training episodes' final observations of
the task. Works on the 39-float state (`reads="state"`) or on 84x84 frames (`reads="pixels"`).

    python -m priors.vip --tasks drawer-open drawer-close --obs-type state --out vip.msgpack
    priors.make_value("vip:vip.msgpack")
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import subprocess
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import serialization

import mjx_envs

from priors.base import PriorInput, ValuePrior, prior_input
from priors.base import value as priors_value
from priors.learned import EMBED, Phi, phi_distance, vip_value
from priors.rollouts import rollout
from priors.specs import make_policy, make_value


def vip_loss(phi_apply, params, o0, o, o_next, g, is_goal, gamma: float = 0.98):
    """VIP's objective (their Eq. 5 with the implementation's r = 1{o = g} - 1)."""
    e0, e, en, eg = (phi_apply(params, x) for x in (o0, o, o_next, g))
    v0, v, vn = -phi_distance(e0, eg), -phi_distance(e, eg), -phi_distance(en, eg)
    r = is_goal.astype(jnp.float32) - 1.0
    return (1 - gamma) * jnp.mean(-v0) + jnp.log(jnp.mean(jnp.exp(-(r + gamma * vn - v))) + 1e-8)


def collect_episodes(task: str, source: str, episodes: int, pixels: bool, seed: int,
                     held_out: int = 0):
    """The successful episodes among `episodes` rollouts of `source`, each cut at its first
    success (so the last frame shows the task done), as (observations [T, ...], 39-float states
    [T, 39]) pairs, and those among `held_out` more rollouts of the same compiled program
    (other resets and noise): (train pairs, held-out pairs)."""
    prior = make_policy(source, task)
    venv = mjx_envs.make_vec(task, episodes + held_out, action_repeat=1, frame_stack=1,
                             obs_type="pixels" if pixels else "state")

    def roll(key):  # reset and actions from the one key; one step short of the horizon
        return rollout(venv, prior, (key, key), steps=venv.episode_steps - 1,
                       record=lambda s, a, s2: (s.obs, venv.state_obs(s),
                                                s2.metrics["success"])).records

    obs, state, succ = (np.swapaxes(x, 0, 1)  # [E, T, ...]
                        for x in jax.device_get(jax.jit(roll)(jax.random.key(seed))))
    train, held = [], []
    for k, (o, st, s) in enumerate(zip(obs, state, succ)):
        if s.any():
            end = int(np.argmax(s > 0)) + 2  # through the first success step
            (train if k < episodes else held).append((o[:end], st[:end]))
    return train, held


def fit_phi(episodes_by_task: dict[int, list], pixels: bool, *, steps: int = 2000,
            batch: int = 256, lr: float = 1e-4, seed: int = 0, chunk: int = 200):
    """-> (phi params, goal embeddings [len(TASK_IDS), EMBED], final loss). The episodes go to
    the device once, as one array of frames; each step samples its batch there (episode, then
    a sub-episode and a consecutive pair in it), `chunk` steps per compiled call."""
    eps = [e for es in episodes_by_task.values() for e in es]
    if not eps:
        raise ValueError("vip: no successful episodes to learn from; use a stronger --source")
    if min(len(e) for e in eps) < 2:
        raise ValueError("vip: every episode needs >= 2 observations")
    frames = jnp.asarray(np.concatenate(eps))
    lens = jnp.asarray([len(e) for e in eps], jnp.int32)
    starts = jnp.concatenate([jnp.zeros(1, jnp.int32), jnp.cumsum(lens)[:-1]])
    net = Phi(pixels)
    params = net.init(jax.random.key(seed), frames[:1])
    opt = optax.adam(lr)

    def sample(key):  # VIP's sampling: a sub-episode [a, b] of one episode, a step in it
        ki, ku = jax.random.split(key)
        i = jax.random.randint(ki, (batch,), 0, len(eps))
        n, u = lens[i], jax.random.uniform(ku, (3, batch))
        a = jnp.minimum((u[0] * (n - 2)).astype(jnp.int32), jnp.maximum(n - 3, 0))
        b = jnp.minimum(a + 1 + (u[1] * (n - 1 - a)).astype(jnp.int32), n - 1)
        t = jnp.minimum(a + (u[2] * (b - a)).astype(jnp.int32), b - 1)
        at = starts[i]
        return (frames[at + a], frames[at + t], frames[at + t + 1], frames[at + b],
                t == b)  # o < g always: r = -1, as in VIP's code

    def step(carry, key):
        p, s = carry
        loss, g = jax.value_and_grad(lambda q: vip_loss(net.apply, q, *sample(key)))(p)
        upd, s = opt.update(g, s, p)
        return (optax.apply_updates(p, upd), s), loss

    fit_chunk = jax.jit(lambda c, keys: jax.lax.scan(step, c, keys))
    carry, loss = (params, opt.init(params)), jnp.full(1, jnp.nan)
    keys = jax.random.split(jax.random.key(seed + 1), steps)
    for k in range(0, steps, chunk):
        carry, loss = fit_chunk(carry, keys[k:k + chunk])
    params = carry[0]
    goals = np.zeros((len(mjx_envs.TASK_IDS), EMBED), np.float32)
    for tid, es in episodes_by_task.items():
        last = jnp.asarray(np.stack([e[-1] for e in es]))
        goals[tid] = np.asarray(net.apply(params, last)).mean(0)
    return params, jnp.asarray(goals), float(loss[-1])


def _ranks(x: np.ndarray) -> np.ndarray:
    return np.argsort(np.argsort(x, kind="stable"), kind="stable").astype(np.float64)


def progress_ranking(prior: ValuePrior, episodes_by_task: dict[int, list],
                     batch: int = 1024) -> dict:
    """How well `prior` orders states by task progress, per task, on successful episodes cut at
    their first success (`collect_episodes`; progress = the step index): `spearman`, the mean
    over episodes of Spearman's rho between V(o_t) and t (1: V rises monotonically to the goal,
    0: unrelated); `end_above_start`, the fraction of episodes whose last state scores above
    their first; `rises`, the fraction of consecutive steps where V goes up. V is computed for
    all frames at once, in fixed-size batches (one compile)."""
    eps = [(tid, e) for tid, es in episodes_by_task.items() for e in es]
    out = {mjx_envs.TASK_IDS[tid]: {"episodes": 0, "spearman": None, "end_above_start": None,
                                    "rises": None} for tid in episodes_by_task}
    if not eps:
        return out
    frames = np.concatenate([e for _, e in eps])
    tids = np.concatenate([np.full(len(e), tid, np.int32) for tid, e in eps])
    pad = -len(frames) % batch
    frames = np.concatenate([frames, np.repeat(frames[-1:], pad, 0)])
    tids = np.concatenate([tids, np.repeat(tids[-1:], pad)])
    value = jax.jit(lambda o, tid: priors_value(prior, _input(o, tid, prior.reads)))
    v_all = np.concatenate([np.asarray(value(frames[i:i + batch], tids[i:i + batch]), np.float64)
                            for i in range(0, len(frames), batch)])
    per_task: dict[int, list] = {}
    start = 0
    for tid, e in eps:
        v = v_all[start:start + len(e)]
        start += len(e)
        r, t = _ranks(v), np.arange(len(v), dtype=np.float64)
        rho = float(np.corrcoef(r, t)[0, 1]) if np.std(r) > 0 else 0.0
        per_task.setdefault(tid, []).append((rho, float(v[-1] > v[0]),
                                             float(np.mean(np.diff(v) > 0))))
    for tid, rows in per_task.items():
        rho, end, rises = np.mean(rows, axis=0)
        out[mjx_envs.TASK_IDS[tid]] = {"episodes": len(rows), "spearman": float(rho),
                                       "end_above_start": float(end), "rises": float(rises)}
    return out


def _input(o, tid, reads: str) -> PriorInput:
    if reads == "pixels":  # the state is unused by a pixel prior
        return prior_input(jnp.zeros(o.shape[:1] + (mjx_envs.OBS_SIZE,)), tid, pixels=o)
    return prior_input(o, tid)


def _provenance(argv, out: str) -> dict:
    """The command line (its --out as the shipped path, `priors/weights/NAME`: no machine's
    folder in a record), the UTC date and the source commit, for the training record."""
    args = sys.argv[1:] if argv is None else list(argv)
    args = [shipped_path(out) if x == out else x for x in args]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=os.path.dirname(os.path.abspath(__file__)),
                                check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {"command": " ".join(["python -m priors.vip"] + [shlex.quote(x) for x in args]),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%MZ"),
            "commit": commit}


def shipped_path(out: str) -> str:
    """Where weights written to `out` ship: priors/weights/ under the file's name."""
    return "priors/weights/" + os.path.basename(out)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description="Train the VIP value prior on prior rollouts; "
                                "writes the weights to --out and its record (training data, "
                                "loss, held-out progress ranking per task) beside them as .json.")
    p.add_argument("--tasks", nargs="+", default=list(mjx_envs.TASKS))
    p.add_argument("--source", default="expert+uniform(0.2)")
    p.add_argument("--obs-type", choices=("state", "pixels"), default="state")
    p.add_argument("--episodes", type=int, default=32, help="rollouts per task")
    p.add_argument("--eval-episodes", type=int, default=16,
                   help="more rollouts per task (other resets and noise), held out for the "
                   "ranking report")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    try:
        tids = [mjx_envs.task_id(t) for t in a.tasks]
        for t in a.tasks:
            make_policy(a.source, t)
    except ValueError as e:
        p.error(str(e))
    if min(a.episodes, a.eval_episodes, a.steps) < 1:
        p.error("--episodes, --eval-episodes and --steps must be >= 1")
    pixels, started = a.obs_type == "pixels", time.time()
    data, held_out = {}, {}
    for tid, t in zip(tids, a.tasks):
        data[tid], held_out[tid] = collect_episodes(t, a.source, a.episodes, pixels, a.seed,
                                                    held_out=a.eval_episodes)
    collected = time.time()
    params, goals, loss = fit_phi({k: [o for o, _ in v] for k, v in data.items()}, pixels,
                                  steps=a.steps, seed=a.seed)
    fitted = time.time()
    obs_of = {k: [o for o, _ in v] for k, v in held_out.items()}
    states_of = {k: [st for _, st in v] for k, v in held_out.items()}
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "wb") as f:
        f.write(serialization.msgpack_serialize({"phi": serialization.to_state_dict(params),
                                                 "goals": np.asarray(goals), "pixels": pixels}))
    record = {"out": shipped_path(a.out), "obs_type": a.obs_type, "tasks": a.tasks,
              "source": a.source,
              "steps": a.steps, "seed": a.seed, "final_loss": loss,
              **_provenance(argv, a.out), "collect_seconds": round(collected - started, 1),
              "fit_seconds": round(fitted - collected, 1),
              "episodes": {mjx_envs.TASK_IDS[k]: len(v) for k, v in data.items()},
              "held_out_ranking": progress_ranking(vip_value(params, goals, pixels), obs_of),
              # the hand-made potential on the same episodes, for reference
              "oracle_ranking": progress_ranking(make_value("oracle"), states_of)}
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump(record, f, indent=2)
    print(json.dumps(record))


if __name__ == "__main__":
    main()
