"""What a `fac train` user sees: the tiled evaluation video, the progress bar's pieces, a
line per evaluation (short on a terminal, JSON in a pipe or with `--json`), the summary line."""

import glob
import json
import os
import sys

import jax
import numpy as np

from fac_jax import TrainConfig, make_train, runner, video
from fac_jax.config import AgentConfig
from fac_jax.progress import (Progress, duration, format_row, format_sweep_done,
                              format_sweep_plan, sub_chunk)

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


ROW = {"frames": 12500, "eval_success_rate": 0.75, "eval_return": 312.4567,
       "wall_time_s": 746.2, "critic_loss": 0.123456, "train_episodes": 3}


def test_sub_chunks_divide_evenly_and_bar_prints_rows(capsys):
    assert [sub_chunk(c) for c in (1, 7, 40, 100, 313)] == [1, 1, 2, 5, 313]
    p = Progress(100, "t", bar=True, json_lines=True)
    p.update(50, 10.0, 0.5)
    p.row({"frames": 50, "eval_success_rate": 0.5}, 10.0)
    p.close()
    assert '"frames": 50' in capsys.readouterr().out


def test_an_evaluation_is_one_short_line_for_people():
    assert format_row(ROW, 1234.4) == ("12,500 frames | success 0.75 | return 312.5 | "
                                       "1,234 frames/s | 12 min 26 s elapsed")
    # a sweep program's row: one success per run
    prog = {"program": "p", "frames": 24, "eval_success_rate": [0.0, 0.5, 1.0],
            "wall_time_s": 3.04}
    assert format_row(prog, 16.0, "program 2/5, 3 runs") == (
        "program 2/5, 3 runs | 24 frames | success mean 0.50, min 0.00, max 1.00 | "
        "16 frames/s | 3 s elapsed")
    assert format_row({**prog, "eval_success_rate": [0.5]}, 0.0, "run-s1") == (
        "run-s1 | 24 frames | success 0.50 | 3 s elapsed")  # evaluated only: no rate
    assert [duration(s) for s in (0.4, 59.6, 61, 3600, 7385)] == [
        "0 s", "1 min 00 s", "1 min 01 s", "1 h 00 min", "2 h 03 min"]


def test_rows_are_json_lines_when_asked_or_not_on_a_terminal(capsys, monkeypatch):
    def printed(**kw):
        p = Progress(100, "t", bar=False, **kw)
        p.row(ROW, 1234.4)
        return capsys.readouterr().out.splitlines()

    (line,) = printed()  # pytest's stdout is no terminal
    assert json.loads(line) == {**ROW, "eval_return": 312.4567, "critic_loss": 0.1235}
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    assert printed() == [format_row(ROW, 1234.4)]
    assert printed(json_lines=True) == [line]
    assert printed(label="x") == [format_row(ROW, 1234.4, "x")]


def test_train_and_sweep_json_flag_and_terminal_pick_the_lines(tmp_path, monkeypatch, capsys):
    """`--json` (or no terminal) reaches the loop and the summary; a terminal alone gets
    sentences."""
    from fac_jax import cli, sweep

    seen = []

    def fake_train(cfg, out, **kw):
        seen.append(kw["json_lines"])
        os.makedirs(out, exist_ok=True)
        return [{**ROW, "frames": 16, "eval_success_rate": 0.25}, ROW]

    monkeypatch.setattr(runner, "train_to_dir", fake_train)
    monkeypatch.setattr(sweep, "run_grid", lambda *a, **kw: seen.append(kw["json_lines"]) or {})
    argv = ["train", "--out", str(tmp_path / "run"), "--no-video"]
    grid = ["sweep", os.path.join(os.path.dirname(__file__), "data", "tiny_grid.py"),
            "--out", str(tmp_path / "sweep")]
    assert cli.main(argv) == 0 and cli.main(grid) == 0
    (summary,) = capsys.readouterr().out.splitlines()
    assert json.loads(summary)["final_success"] == 0.75
    monkeypatch.setattr(sys.stdout, "isatty", lambda: True)
    assert cli.main(argv) == 0 and cli.main(grid) == 0
    (summary,) = capsys.readouterr().out.splitlines()
    assert summary.startswith("done: 12,500 frames in 12 min 26 s; success final 0.75, best "
                              "0.75 at 12,500 frames; files in ")
    assert cli.main(argv + ["--json"]) == 0 and cli.main(grid + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 12500
    assert seen == [True, True, False, False, True, True]
    # contradicting flags: one line, before anything runs
    assert cli.main(argv + ["--json", "--agent.lr", "0.1", "--set", "agent.lr=0.2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fac train: error: --agent.lr 0.1 and --set agent.lr=0.2 disagree")
    assert len(err.splitlines()) == 1 and len(seen) == 6, err


def test_sweep_plan_and_end_lines_for_people():
    plan = {"sweep": "tiny", "runs": 10, "missing": 4, "programs": 1, "devices": 2}
    assert format_sweep_plan(plan) == "sweep tiny: 10 runs, 4 to run in 1 program (2 devices)"
    assert format_sweep_plan(plan | {"programs": 3, "devices": 1, "process": 0,
                                     "processes": 2}) == (
        "sweep tiny: 10 runs, 4 to run in 3 programs (process 0 of 2, 1 device)")
    end = {"programs_run": 1, "programs": 2, "complete": False, "wall_time_s": 75.0,
           "summary": "o/summary.csv", "figure": "o/tiny.png", "report": "o/report.md"}
    assert format_sweep_done(end) == (
        "stopped after 1 of 2 programs in 1 min 15 s; summary o/summary.csv; figure "
        "o/tiny.png; report o/report.md; rerun the same command to resume")
    assert format_sweep_done(end | {"programs_run": 2, "complete": True}).startswith(
        "done: 2 of 2 programs in 1 min 15 s; summary o/summary.csv;")
    # one program of a larger grid: done, and the grid's runs still to run said
    assert format_sweep_done(end | {"programs_run": 2, "complete": True, "runs_missing": 15}
                             ).endswith("report o/report.md; 15 of the grid's runs not run yet")


def test_train_ends_with_a_summary_of_its_rows_and_logs_to_wandb(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    rows = runner.train_to_dir(TINY, str(tmp_path), video=False, bar=False, json_lines=False,
                               wandb=True)
    lines = [x for x in capsys.readouterr().out.splitlines() if " frames | success " in x]
    assert len(lines) == len(rows)  # one short line per evaluation, its numbers the row's
    assert lines[-1].startswith(f"{rows[-1]['frames']:,} frames | success "
                                f"{rows[-1]['eval_success_rate']:.2f} | return ")
    assert " frames/s | " in lines[-1] and lines[-1].endswith(" s elapsed")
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
    lines = re.sub(r"#[^\n]*|\\\n", " ", block).split("\n")  # one line per command
    first = next(x for x in lines if x.strip().startswith("fac "))
    assert first.split()[1:] == README_COMMAND
