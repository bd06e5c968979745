"""Cross-check against the original benchmark: the SAME FAC config (state obs) trained on our
MJX Franka port and on Meta-World's own Sawyer tasks (CPU MuJoCo, `mjx_envs.sawyer`).

    python -m experiments.sawyer_compare --tasks drawer-close button-press-topdown \
        --frames 30000 --seeds 1 --hidden-dim 256 --out results/sawyer

First measures the priors on both envs (`--prior-episodes` random resets, action repeat 1):
policy priors' success rate (our JAX `expert`, and Meta-World's numpy scripted policy as the
`metaworld` host prior) and the `oracle` value prior's potential at reset / at the end.
Then trains each (env, task, seed) with `fac train`'s host loop (`fac_jax.runner.train_to_dir`:
same eval schedule, metrics rows, checkpoints; no video) into OUT/runs/ENV-TASK-sSEED/.
Writes OUT/sawyer_compare.csv (env, task, seed, frames, eval_success_rate, eval_return,
wall_time_s), OUT/sawyer_compare.png (a panel per task: eval success vs frames, both envs;
mean and min-max over seeds) and OUT/summary.json, and prints the summary as JSON.
Finished runs are skipped when rerun; an unfinished one starts over (the host env is stateful,
so a checkpoint cannot be resumed on it).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import platform
import shutil
import time
import warnings

import jax
import jax.numpy as jnp
import numpy as np

import mjx_envs
import priors
from fac_jax.demo import scripted_policy
from fac_jax import run_files, runner
from fac_jax.config import AgentConfig, PriorConfig, TrainConfig, validate
from fac_jax.settings import FIELDS_HELP, add_set_argument, settle
from mjx_envs.sawyer import make_sawyer_vec
from priors.rates import rate_record

ENVS = ("mjx", "sawyer")  # our MJX Franka port, Meta-World's Sawyer on the host
CSV_FIELDS = ("env", "task", "seed", "frames", "eval_success_rate", "eval_return",
              "wall_time_s")
_POLICY_CACHE: dict[str, object] = {}


def _mw_policy(task: str):
    if task not in _POLICY_CACHE:
        _POLICY_CACHE[task] = scripted_policy(task)
    return _POLICY_CACHE[task]


def _mw_actions(state: np.ndarray, task_id: np.ndarray) -> np.ndarray:
    """Meta-World's scripted policy of each row's task, on the host."""
    flat = np.asarray(state, np.float64).reshape(-1, mjx_envs.OBS_SIZE)
    tids = np.asarray(task_id).reshape(-1)
    out = np.zeros((flat.shape[0], mjx_envs.ACTION_SIZE), np.float32)
    for j, (obs, t) in enumerate(zip(flat, tids)):
        out[j] = np.clip(_mw_policy(mjx_envs.TASK_IDS[int(t)]).get_action(obs), -1.0, 1.0)
    return out.reshape(np.shape(state)[:-1] + (mjx_envs.ACTION_SIZE,))


def metaworld_policy() -> priors.PolicyPrior:
    """`metaworld`: Meta-World's numpy scripted policy as a host policy prior."""
    return priors.from_callable(_mw_actions, "policy", name="metaworld")


def random_policy() -> priors.PolicyPrior:
    """`random`: uniform actions in [-1, 1] (a baseline for how easy a task is)."""
    return priors.PolicyPrior(
        params=(), act_fn=lambda p, inp, c, k: (jax.random.uniform(
            k, inp.batch_shape + (mjx_envs.ACTION_SIZE,), minval=-1.0, maxval=1.0), c),
        name="random")


def register_priors() -> None:
    """Registers the `metaworld` and `random` policy priors (again is harmless) and silences
    Meta-World's P-gain warnings."""
    # Meta-World's policies warn about their P-gains on every new call site
    warnings.filterwarnings("ignore", message="Constant\\(s\\) may be too high")
    priors.register_policy("metaworld", metaworld_policy)
    priors.register_policy("random", random_policy)


def make_env(env: str, task: str, num_envs: int, *, action_repeat: int, seed: int):
    """A VecEnv of `env` ("mjx" or "sawyer") with state obs."""
    if env == "mjx":
        return mjx_envs.make_vec(task, num_envs, obs_type="state", action_repeat=action_repeat)
    if env == "sawyer":
        return make_sawyer_vec(task, num_envs, action_repeat=action_repeat, seed=seed)
    raise ValueError(f"env must be one of {ENVS}, got {env!r}")


# ----------------------------------------------------------------------------- priors
def prior_rates(env: str, task: str, policy: str, episodes: int, seed: int = 0) -> dict:
    """The policy prior alone from `episodes` random resets for the task's horizon (action
    repeat 1): success at any step (`priors.rates.rate_record`: with its Wilson 95% interval),
    and the oracle value prior at reset / at the last step / at the first success. Policies: `priors.make_policy`'s, `metaworld` and `random`."""
    register_priors()
    venv = make_env(env, task, episodes, action_repeat=1, seed=seed)
    prior = priors.make_policy(policy, task)
    oracle = priors.make_value("oracle")
    tid = mjx_envs.task_id(task)

    def oracle_v(obs):
        return priors.value(oracle, priors.prior_input(obs, tid))

    def run(key):
        r = priors.rollout(venv, prior, key, record=lambda s, a, s2: (
            oracle_v(venv.final_state_obs(s2)), s2.metrics["success"]))
        vs, succ = r.records  # [steps, episodes]
        hit = succ > 0
        v_first = jnp.take_along_axis(vs, jnp.argmax(hit, axis=0)[None], axis=0)[0]
        v_win = jnp.where(hit.any(axis=0), v_first, jnp.nan)
        return r.won, oracle_v(venv.state_obs(r.first)), vs[-1], v_win

    t0 = time.perf_counter()
    won, v0, v_end, v_win = jax.device_get(jax.jit(run)(jax.random.key(seed)))
    if hasattr(venv, "close"):
        venv.close()
    rate = rate_record(won)
    return {"env": env, "task": task, "policy": policy, "episodes": episodes,
            "success_rate": rate["rate"], "success_ci95": rate["ci95"],
            "oracle_v_reset": float(v0.mean()),
            "oracle_v_end": float(v_end.mean()),
            "oracle_v_first_success": float(np.nanmean(v_win)) if won.any() else None,
            "wall_s": round(time.perf_counter() - t0, 1)}


# ----------------------------------------------------------------------------- training
def fac_config(task: str, seed: int, args) -> TrainConfig:
    cfg = TrainConfig(task=task, obs_type="state", num_envs=args.num_envs, frames=args.frames,
                      eval_every_frames=args.eval_every_frames,
                      eval_episodes=args.eval_episodes, seed=seed,
                      agent=AgentConfig(hidden_dim=args.hidden_dim),
                      prior=PriorConfig(policy=args.policy_prior, value=args.value_prior,
                                        success=args.success_prior))
    cfg = settle(cfg, getattr(args, "rest", []), args.set, "python -m experiments.sawyer_compare")
    validate(cfg)  # before the prior rates are measured (training checks it again)
    return cfg


def _train(cfg: TrainConfig, out: str, envs) -> list[dict]:
    """`fac train`'s host loop on `envs` (None: our MJX port)."""
    kw = dict(video=False, progress=True)
    if envs is None:
        return runner.train_to_dir(cfg, out, **kw)
    return runner.train_to_dir(cfg, out, envs=envs, **kw)


def run_one(env: str, cfg: TrainConfig, out: str) -> list[dict]:
    """One training run into `out`; a finished one (done.json) is read back instead."""
    done_path = os.path.join(out, "done.json")
    if os.path.exists(done_path):
        return run_files.read_rows(os.path.join(out, "metrics.csv"))
    if os.path.exists(out):
        print(json.dumps({"restart": out}), flush=True)
        shutil.rmtree(out)
    envs = None
    if env == "sawyer":
        envs = (make_sawyer_vec(cfg.task, cfg.num_envs, action_repeat=cfg.action_repeat,
                              seed=cfg.seed),
                make_sawyer_vec(cfg.task, cfg.eval_episodes, action_repeat=cfg.action_repeat,
                              seed=cfg.seed + 10_000))
    try:
        rows = _train(cfg, out, envs)
    finally:
        for e in envs or ():
            e.close()
    with open(done_path, "w") as f:
        json.dump({"env": env, "task": cfg.task, "seed": cfg.seed,
                   "wall_time_s": rows[-1]["wall_time_s"]}, f)
    return rows


# ----------------------------------------------------------------------------- outputs
def write_csv(path: str, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in CSV_FIELDS})


def plot(path: str, rows: list[dict], tasks) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.2), dpi=120,
                             squeeze=False)
    labels = {"mjx": "MJX Franka (ours)", "sawyer": "Meta-World Sawyer"}
    for ax, task in zip(axes[0], tasks):
        for env, color in zip(ENVS, ("tab:blue", "tab:orange")):
            mine = [r for r in rows if r["env"] == env and r["task"] == task]
            if not mine:
                continue
            frames = sorted({r["frames"] for r in mine})
            ys = [[r["eval_success_rate"] for r in mine if r["frames"] == fr]
                  for fr in frames]
            mean = [float(np.mean(y)) for y in ys]
            ax.plot(frames, mean, marker="o", color=color, label=labels[env])
            if len({r["seed"] for r in mine}) > 1:
                ax.fill_between(frames, [min(y) for y in ys], [max(y) for y in ys],
                                color=color, alpha=0.2)
        ax.set(title=task, xlabel="frames", ylabel="eval success rate", ylim=(-0.05, 1.05))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def summarize(rows: list[dict], tasks, seeds, cfg_example: TrainConfig, rates) -> dict:
    runs = []
    for task in tasks:
        for env in ENVS:
            for seed in seeds:
                mine = sorted((r for r in rows if (r["env"], r["task"], r["seed"]) ==
                               (env, task, seed)), key=lambda r: r["frames"])
                if not mine:
                    continue
                hit = [r["frames"] for r in mine if r["eval_success_rate"] >= 0.9]
                runs.append({"env": env, "task": task, "seed": seed,
                             "curve": [[r["frames"], r["eval_success_rate"]] for r in mine],
                             "eval_return": [round(r["eval_return"], 1) for r in mine],
                             "final_success": mine[-1]["eval_success_rate"],
                             "frames_to_0.9": hit[0] if hit else None,
                             "wall_time_s": round(mine[-1]["wall_time_s"], 1)})
    cfg = dataclasses.asdict(cfg_example)
    cfg.pop("seed")
    cfg.pop("task")
    return {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                        "jax_devices": [str(d) for d in jax.devices()]},
            "config": cfg, "prior_rates": rates, "runs": runs}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", nargs="+", default=["drawer-close", "button-press-topdown"])
    p.add_argument("--frames", type=int, default=30_000)
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--out", default="results/sawyer")
    p.add_argument("--hidden-dim", type=int, default=256)
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--eval-every-frames", type=int, default=5000)
    p.add_argument("--eval-episodes", type=int, default=10)
    p.add_argument("--policy-prior", default="expert",
                   help="expert (our JAX port of Meta-World's policies) or metaworld "
                        "(Meta-World's numpy policy on the host)")
    p.add_argument("--value-prior", default="oracle")
    p.add_argument("--success-prior", default="ground_truth")
    p.add_argument("--envs", nargs="+", default=list(ENVS), choices=ENVS)
    p.add_argument("--prior-episodes", type=int, default=20,
                   help="resets per prior-rate measurement (0: skip)")
    p.add_argument("--prior-policies", nargs="+", default=["expert", "metaworld", "random"])
    p.add_argument("--prior-rates-only", action="store_true")
    add_set_argument(p, help="further config fields for both envs' runs, e.g. "
                     "agent.kl_std=0.1; or their flags (--agent.kl-std 0.1): " + FIELDS_HELP)
    a, rest = p.parse_known_args(argv)
    a.rest = rest  # config flags, for fac_config
    register_priors()
    tasks = [mjx_envs.canonical_task(t) for t in a.tasks]
    seeds = list(range(1, a.seeds + 1))
    cfgs = {(t, s): fac_config(t, s, a) for t in tasks for s in seeds}  # fail fast
    os.makedirs(a.out, exist_ok=True)

    rates = []
    if a.prior_episodes > 0:
        for task in tasks:
            for env in a.envs:
                for pol in a.prior_policies:
                    r = prior_rates(env, task, pol, a.prior_episodes)
                    rates.append(r)
                    print(json.dumps(r), flush=True)
        with open(os.path.join(a.out, "prior_rates.json"), "w") as f:
            json.dump(rates, f, indent=1)
    if a.prior_rates_only:
        return {"prior_rates": rates}

    rows = []
    for task in tasks:
        for seed in seeds:
            for env in a.envs:
                out = os.path.join(a.out, "runs", f"{env}-{task}-s{seed}")
                for r in run_one(env, cfgs[task, seed], out):
                    rows.append({"env": env, "task": task, "seed": seed,
                                 "frames": int(r["frames"]),
                                 "eval_success_rate": float(r["eval_success_rate"]),
                                 "eval_return": float(r["eval_return"]),
                                 "wall_time_s": float(r["wall_time_s"])})
                write_csv(os.path.join(a.out, "sawyer_compare.csv"), rows)
    plot(os.path.join(a.out, "sawyer_compare.png"), rows, tasks)
    summary = summarize(rows, tasks, seeds, cfgs[tasks[0], seeds[0]], rates)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps(summary), flush=True)
    return summary


if __name__ == "__main__":
    main()
