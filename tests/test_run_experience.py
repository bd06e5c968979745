"""What a `fac train` user sees: the tiled evaluation video, the progress bar's pieces, the
summary line."""

import glob
import os

import jax
import numpy as np

from fac_jax import TrainConfig, make_train, runner, video
from fac_jax.config import AgentConfig
from fac_jax.progress import Progress, sub_chunk

TINY = TrainConfig(task="drawer-close", num_envs=2, eval_episodes=2, frames=32, seed_frames=8,
                   replay_size=200, eval_every_frames=16, success_buffer_episodes=4,
                   impl="cpu", agent=AgentConfig(hidden_dim=16, batch_size=4, feature_dim=8))


def test_tile_frames_successful_episodes_green_and_lays_out_a_grid():
    frames = np.zeros((2, 3, 20, 20, 3), np.uint8)
    won = np.array([[0, 1, 0], [1, 1, 0]], np.float32)
    grid = video.tile(frames, won)
    assert grid.shape == (2, 40, 40, 3)  # 3 episodes: 2 x 2 tiles
    assert (grid[0, 0, 20] == video.GREEN).all() and (grid[0, 0, 0] == 0).all()
    assert (grid[1, 0, 0] == video.GREEN).all() and (grid[1, 20, 0] == 0).all()
    assert (grid[:, 10, 10] == 0).all()  # inside a tile: the image itself


def test_eval_video_renders_its_own_size(tmp_path, monkeypatch):
    init, _, _ = make_train(TINY)
    agent = jax.jit(init)(jax.random.key(0)).agent
    frames, won = video.rollout_frames(TINY, agent, size=48, episodes=2)
    assert frames.shape[1:] == (2, 48, 48, 3) and frames.dtype == np.uint8
    assert frames.shape[0] == 63 and won.shape == (63, 2)  # 125 env steps at action repeat 2
    assert frames.std() > 0
    if video.encoder_available():  # imageio-ffmpeg (the [video] extra) installed
        path = video.write_eval_video(TINY, agent, str(tmp_path / "eval"), size=32, episodes=1)
        assert path.endswith(".mp4") and os.path.getsize(path) > 0
    monkeypatch.setattr(video, "encoder_available", lambda: False)
    path = video.write_eval_video(TINY, agent, str(tmp_path / "eval"), size=32, episodes=1)
    assert path.endswith(".gif") and os.path.getsize(path) > 0


def test_sub_chunks_divide_evenly_and_bar_prints_rows(capsys):
    assert [sub_chunk(c) for c in (1, 7, 40, 100, 313)] == [1, 1, 2, 5, 313]
    p = Progress(100, "t", bar=True)
    p.update(50, 10.0, 0.5)
    p.row({"frames": 50, "eval_success_rate": 0.5})
    p.close()
    assert '"frames": 50' in capsys.readouterr().out


def test_train_ends_with_a_summary_of_its_rows_and_logs_to_wandb(tmp_path, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    rows = runner.train_to_dir(TINY, str(tmp_path), video=False, progress=False, wandb=True)
    s = runner.summary(rows, str(tmp_path))
    assert s["frames"] == rows[-1]["frames"] >= 32 and len(rows) >= 2
    assert s["final_success"] == rows[-1]["eval_success_rate"]
    assert s["best_success"] == max(r["eval_success_rate"] for r in rows)
    assert {"metrics.csv", "checkpoint.npz", "config.json", "success.png", "terms.png",
            "wandb-id"} <= set(s["files"])
    # the offline W&B run of that id holds the evaluation rows (its records are protobuf:
    # field names appear as written); the update's terms were NaN in the first row only
    run_id = (tmp_path / "wandb-id").read_text()
    (record,) = glob.glob(str(tmp_path / "wandb" / "offline-run-*" / f"run-{run_id}.wandb"))
    data = open(record, "rb").read()
    assert b"eval_success_rate" in data and b"critic_loss" in data and b"NaN" not in data


def test_wandb_asked_for_without_the_package_fails_before_any_work(tmp_path, monkeypatch):
    import sys

    import pytest

    monkeypatch.setitem(sys.modules, "wandb", None)  # import wandb -> ImportError
    with pytest.raises(ValueError, match="pip install wandb"):
        runner.train_to_dir(TINY, str(tmp_path / "run"), video=False, progress=False,
                            wandb=True)
    assert not (tmp_path / "run").exists()


def test_summary_reports_the_last_row_and_the_first_best_row(tmp_path):
    rows = [{"frames": f, "eval_success_rate": r, "wall_time_s": w}
            for f, r, w in [(10, 0.1, 1.0), (20, 0.8, 2.0), (30, 0.8, 3.0), (40, 0.3, 4.04)]]
    s = runner.summary(rows, str(tmp_path))
    assert (s["final_success"], s["best_success"], s["best_at_frames"]) == (0.3, 0.8, 20)
    assert (s["frames"], s["wall_time_s"]) == (40, 4.0)
    assert runner.summary([], str(tmp_path)) == {"out": str(tmp_path), "frames": 0}


def test_first_command_script_times_the_readme_command():
    """experiments/first_command.py times the README's first command, word for word."""
    import re

    from experiments.first_command import README_COMMAND

    readme = open(os.path.join(os.path.dirname(__file__), "..", "README.md")).read()
    block = readme.split("## Two commands", 1)[1].split("```")[1]
    first = re.sub(r"#[^\n]*|\\\n", " ", block).split("fac ")[1]  # the first command's words
    assert first.split() == README_COMMAND
