"""What a sweep takes from finished run folders: `fac sweep --copy-runs-from` seeds it with
the finished runs of earlier sweep folders (its own runs only, configs checked), as
experiments/gpu/sweep.sh's FROM does; their status.json gives the wall time expected of a
program (`--list-programs`' expected_s, sweep.sh's FIT)."""

import json
import os
from types import SimpleNamespace

import pytest

from fac_jax import cli
from fac_jax.sweep import expand, load_grid
from fac_jax.sweep.execute import run_config_json, run_dir
from fac_jax.sweep.programs import Program
from fac_jax.sweep.run import copy_finished_runs, expected_seconds, resumed_share

GRID = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "tiny_grid.py")


def _finished(folder, run, config=None, mark=""):
    d = run_dir(str(folder), run)
    os.makedirs(d)
    with open(os.path.join(d, "config.json"), "w") as f:
        f.write(config or run_config_json(run))
    with open(os.path.join(d, "status.json"), "w") as f:
        json.dump({"status": "done", "mark": mark}, f)


def test_only_this_sweeps_finished_runs_are_copied_the_first_folders_first(tmp_path):
    a, b, c, *_ = expand(load_grid(GRID))
    first, second, out = tmp_path / "first", tmp_path / "second", tmp_path / "out"
    _finished(first, a, mark="first")
    _finished(first, b, config=json.dumps({"seed": 7}))  # another grid's run of that name
    os.makedirs(first / "runs" / "other-task--x--s1")  # not a run of this sweep
    (first / "report.md").write_text("another grid's report")
    _finished(second, a, mark="second")
    _finished(second, c)
    os.makedirs(run_dir(str(second), b))  # unfinished: no status.json
    got = copy_finished_runs(GRID, str(out), [str(first), str(second)])
    assert got == {"copied": 2, "from": {str(first): 1, str(second): 1}}
    assert sorted(os.listdir(out / "runs")) == sorted([a.name, c.name])
    assert json.load(open(os.path.join(run_dir(str(out), a), "status.json")))["mark"] == "first"
    assert sorted(os.listdir(out)) == ["runs"]  # no outputs of another sweep
    again = copy_finished_runs(GRID, str(out), [str(second)])  # runs already there are kept
    assert again["copied"] == 0


def test_copy_runs_from_is_one_json_line_and_bad_input_is_rc_2(tmp_path, capsys):
    a = expand(load_grid(GRID))[0]
    _finished(tmp_path / "src", a)
    out = str(tmp_path / "out")
    assert cli.main(["sweep", GRID, "--out", out, "--copy-runs-from", str(tmp_path / "src")]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["copied"] == 1
    assert cli.main(["sweep", GRID, "--out", out, "--copy-runs-from",
                     str(tmp_path / "nowhere")]) == 2
    assert "holds no runs/ folder" in capsys.readouterr().err
    assert cli.main(["sweep", GRID, "--out", out, "--copy-runs-from", str(tmp_path / "src"),
                     "--program", "0"]) == 2
    assert "--copy-runs-from runs no program: drop --program" in capsys.readouterr().err


def test_expected_seconds_bounds_an_unfinished_size_by_a_smaller_finished_one(tmp_path):
    """A size none has finished gets the largest median of a smaller finished size of its
    method (a lower bound); a larger one, or another method's, says nothing."""
    def prog(i, method, n, wall=None):
        runs = tuple(SimpleNamespace(name=f"p{i}-r{j}") for j in range(n))
        for r in runs if wall is not None else ():
            os.makedirs(tmp_path / "runs" / r.name)
            with open(tmp_path / "runs" / r.name / "status.json", "w") as f:
                json.dump({"status": "done", "program_wall_time_s": wall}, f)
        return Program(f"p{i}", method, runs)

    got = expected_seconds(str(tmp_path), [
        prog(0, "fac", 3, 300.0), prog(1, "fac", 3, 400.0), prog(2, "fac", 9),
        prog(3, "fac", 2), prog(4, "drqv2", 9), prog(5, "fac", 18, 600.0)])
    assert got == {("fac", 3): 350.0, ("fac", 9): 350.0, ("fac", 18): 600.0}


def test_resumed_share_is_the_least_frames_a_checkpointed_programs_runs_reached(tmp_path):
    a, b, *_ = expand(load_grid(GRID))
    prog, out = Program("p", "fac", (a, b)), str(tmp_path)
    for r, share in ((a, 2), (b, 4)):  # half and a quarter of their frames
        os.makedirs(run_dir(out, r))
        with open(os.path.join(run_dir(out, r), "metrics.csv"), "w") as f:
            f.write(f"frames,eval_success_rate\n{r.cfg.frames // share},0.0\n")
    assert resumed_share(out, prog) == 0.0  # rows but no checkpoint: a rerun starts over
    os.makedirs(tmp_path / "programs" / "p")
    (tmp_path / "programs" / "p" / "checkpoint.npz").write_bytes(b"")
    assert resumed_share(out, prog) == pytest.approx(b.cfg.frames // 4 / b.cfg.frames)
    for r in (a, b):
        with open(os.path.join(run_dir(out, r), "status.json"), "w") as f:
            json.dump({"status": "done"}, f)
    assert resumed_share(out, prog) == 1.0
