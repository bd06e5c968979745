"""`fac sweep --copy-runs-from`: a sweep seeded with the finished runs of earlier sweep folders
(its own runs only, configs checked), as experiments/gpu/sweep.sh's FROM does."""

import json
import os

from fac_jax import cli
from fac_jax.sweep import expand, load_grid
from fac_jax.sweep.execute import run_config_json, run_dir
from fac_jax.sweep.run import copy_finished_runs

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
