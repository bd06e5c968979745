"""experiments.eval_probe: its deterministic rollout is the evaluation (same resets, same
success and return), and its stall terms mark an actor that never moves."""

import json

import jax
import numpy as np
import pytest

from experiments.eval_probe import main, make_probe
from fac_jax import AgentConfig, TrainConfig, make_train, run_files

TINY = TrainConfig(task="drawer-close", num_envs=2, seed_frames=8, replay_size=400,
                   eval_episodes=3, success_buffer_episodes=4, frames=48, eval_every_frames=24,
                   agent=AgentConfig(batch_size=8, hidden_dim=32, feature_dim=8))


def _trained():
    trainer = make_train(TINY)
    ts = jax.jit(trainer.init)(jax.random.key(0))
    ts, _ = jax.jit(lambda t: trainer.iterate(t, 12))(ts)
    return trainer, ts


def test_probe_success_is_the_evaluation_on_the_same_resets():
    trainer, ts = _trained()
    key = run_files.eval_key(1, 12)
    ev = jax.jit(trainer.evaluate)(ts, key)
    p = jax.jit(make_probe(trainer, [0.3], 0.5))(ts, key)
    assert float(p["success"]) == float(ev["eval_success_rate"])
    np.testing.assert_allclose(float(p["return"]), float(ev["eval_return"]), rtol=1e-5)
    assert float(ev["eval_return"]) != 0.0  # the dense return tells the resets apart
    assert all(np.isfinite(float(v)) for v in p.values())
    assert float(p["states_all"]) == trainer.setup.eval_env.episode_steps * TINY.eval_episodes


def test_an_actor_whose_mean_is_zero_stalls_in_every_episode():
    trainer, ts = _trained()
    still = ts.replace(agent=ts.agent.replace(
        actor=jax.tree.map(lambda x: x * 0, ts.agent.actor)))  # tanh(0): no motion at all
    p = jax.jit(make_probe(trainer, [], 0.5))(still, run_files.eval_key(1, 12))
    quarter = trainer.setup.eval_env.episode_steps // 4
    assert float(p["success"]) == 0.0 and float(p["stall"]) == 1.0
    assert float(p["states_stalled"]) == quarter * TINY.eval_episodes
    assert float(p["mu_xyz_all"]) == 0.0 and float(p["expert_xyz_stalled"]) > 0.5


def test_bad_seed_counts_are_refused_before_anything_compiles(capsys):
    for argv in (["--seeds", "0"], ["--first-seed", "-1"]):
        with pytest.raises(SystemExit):
            main(argv)
        assert "--first-seed >= 0" in capsys.readouterr().err


def test_first_seed_names_the_rows_and_seeds_the_run(capsys):
    tiny = ["--frames", "48", "--eval-every-frames", "24", "--noise", "--set", "num_envs=2",
            "seed_frames=8", "replay_size=400", "eval_episodes=3", "success_buffer_episodes=4",
            "agent.batch_size=8", "agent.hidden_dim=32", "agent.feature_dim=8"]
    rows = {}
    for first in (1, 4):
        main(["--seeds", "1", "--first-seed", str(first)] + tiny)
        out = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
        assert [r["seed"] for r in out] == [first, first] and [r["frames"] for r in out] == [24, 48]
        rows[first] = out[-1]
    assert rows[1]["q_mean"] != rows[4]["q_mean"]  # another seed, another run
