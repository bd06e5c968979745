"""A success classifier trained the paper's way: replay files from FAC runs
(experiments.success_replay), then `priors.learned_success --data`."""

import json

import numpy as np
import pytest

import mjx_envs
from priors import learned_success as ls


def _file(path, task, envs=4, rows=10, seed=0):
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1, 1, (envs * rows, 39)).astype(np.float32)
    np.savez(path, states=states, success=states[:, 0] > 0.3,
             env=np.repeat(np.arange(envs), rows), task=task)
    return str(path)


def test_replay_dataset_holds_out_whole_envs_and_subsamples_the_rest(tmp_path):
    a, b = _file(tmp_path / "a.npz", "drawer-open"), _file(tmp_path / "b.npz", "hammer", seed=1)
    (xs, ts, _), (hx, ht, hy) = ls.replay_dataset([a, b], samples=10_000, held_out_envs=1,
                                                   seed=0)
    assert len(xs) == 2 * 30 and len(hx) == 2 * 10  # env 3 of each file held out
    drawer, hammer = mjx_envs.task_id("drawer-open"), mjx_envs.task_id("hammer")
    with np.load(a) as z:
        assert np.array_equal(hx[ht == drawer], z["states"][z["env"] == 3])
        assert np.array_equal(hy[ht == drawer], z["success"][z["env"] == 3].astype(np.float32))
    assert set(ts) == {drawer, hammer}
    (sx, _, _), _ = ls.replay_dataset([a, b], samples=25, held_out_envs=1, seed=0)
    assert len(sx) == 25 and len({tuple(r) for r in sx}) == 25
    assert ls.replay_tasks([a, b]) == ["drawer-open", "hammer"]
    with pytest.raises(ValueError, match="has 4 envs; hold out 1 to 3"):
        ls.replay_dataset([a], samples=10, held_out_envs=4, seed=0)
    with pytest.raises(ValueError, match="no file"):
        ls.replay_tasks([str(tmp_path / "missing.npz")])
    np.savez(tmp_path / "bad.npz", states=np.zeros((2, 39)))
    with pytest.raises(ValueError, match="not a file of experiments.success_replay"):
        ls.replay_tasks([str(tmp_path / "bad.npz")])


def test_training_on_replay_files_records_both_held_out_sets(tmp_path, monkeypatch):
    files = [_file(tmp_path / f"{t}.npz", t, rows=200, seed=i)
             for i, t in enumerate(("drawer-open", "drawer-close"))]
    rng = np.random.default_rng(2)

    def scripted(tasks, sources, episodes, seed):  # stands in for the rollouts' held-out set
        x = rng.uniform(-1, 1, (60, 39)).astype(np.float32)
        return x, rng.integers(0, 2, 60).astype(np.int32), (x[:, 0] > 0.3).astype(np.float32)

    monkeypatch.setattr(ls, "dataset", scripted)
    out = tmp_path / "cls.msgpack"
    ls.main(["--data", *files, "--samples", "1000", "--held-out-envs", "1", "--epochs", "40", "--out", str(out)])
    rec = json.loads(out.with_suffix(".json").read_text())
    assert rec["tasks"] == ["drawer-open", "drawer-close"]
    assert rec["sources"] == ["replay: drawer-open.npz drawer-close.npz"]
    assert rec["train"]["samples"] == 1000 and rec["held_out"]["samples"] == 400
    assert rec["scripted_held_out"]["samples"] == 60
    assert set(rec["held_out_per_task"]) == {"drawer-open", "drawer-close"}
    # the rule (state[0] > 0.3) is learnable: the held-out rates show it was learned
    assert rec["held_out"]["false_positive"] < 0.2 and rec["held_out"]["false_negative"] < 0.3


def test_collect_task_labels_a_real_runs_replay_with_the_env_flag(tmp_path):
    """A tiny paper-like FAC run on drawer-close (its resets often start closed enough to
    count): the replay file's labels are the env's success flags, some of them set."""
    from experiments import success_replay as sr

    sets = {"agent.hidden_dim": 32, "num_envs": 2, "seed_frames": 200,
            "eval_every_frames": 600, "eval_episodes": 1}
    line = sr.collect_task("drawer-close", str(tmp_path), 600, 1, sets)
    with np.load(tmp_path / "drawer-close.npz") as z:
        assert z["states"].shape == (300, 39) and line["rows"] == 300
        assert 0 < z["success"].sum() == line["positives"] < 300
        assert list(np.unique(z["env"])) == [0, 1] and str(z["task"]) == "drawer-close"
