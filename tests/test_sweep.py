"""`fac sweep` end to end on CPU at toy sizes: planning, outputs, seeds, identical configs,
a diverging run kept apart, resume (between and inside programs), and sharding over two fake
CPU devices in each of two jax.distributed processes giving the results of one device."""

import contextlib
import csv
import functools
import glob
import io
import json
import os
import re
import socket
import subprocess
import sys

import numpy as np
import pytest

from fac_jax.sweep import BUILTIN, expand, group, load_grid, run_grid
from fac_jax import cli
from fac_jax.config import parse_sets

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GRID = os.path.join(ROOT, "tests", "data", "tiny_grid.py")
NUMERIC = ("frames", "eval_success_rate", "eval_return", "critic_loss", "actor_loss", "q",
           "reward", "l_reg")


def test_bad_grids_fail_before_compile(tmp_path):
    with pytest.raises(ValueError, match="unknown grid"):
        load_grid("policy-nosie")
    with pytest.raises(FileNotFoundError):
        load_grid(str(tmp_path / "missing.py"))
    bad = tmp_path / "bad.py"
    bad.write_text("from fac_jax.sweep import Grid, Variant\n"
                   "GRID = Grid('bad', (Variant('typo', overrides={'agent.lamda': 1.0}),))\n")
    with pytest.raises(ValueError, match="variant 'typo'.*unknown config field"):
        run_grid(str(bad), str(tmp_path / "out"), progress=False)
    assert not os.path.exists(tmp_path / "out" / "runs")
    assert cli.main(["sweep", "policy-noise", "--tasks", "hammer-time", "--out",
                     str(tmp_path / "o2")]) == 2
    # --set must not undo what a variant tests (here "w/o value prior"'s oracle(0))
    assert cli.main(["sweep", "prior-ablation", "--set", "prior.value=oracle", "--out",
                     str(tmp_path / "o3")]) == 2
    with pytest.raises(ValueError, match="would replace variant 'w/o value prior'"):
        expand(BUILTIN["prior-ablation"], tasks=["drawer-close"], extra={"prior.value": "oracle"})
    assert expand(BUILTIN["prior-ablation"], tasks=["drawer-close"], seeds=1,
                  extra={"prior.value": "oracle(0)", "agent.hidden_dim": 64})
    with pytest.raises(ValueError, match="PATH=VALUE"):
        parse_sets(["agent.lam"])
    assert parse_sets(["agent.lam=10", "obs_type=pixels"]) == {"agent.lam": 10,
                                                               "obs_type": "pixels"}
    assert cli.main(["sweep", "policy-noise", "--set", "agent.lam", "--out",
                     str(tmp_path / "o4")]) == 2


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(ROOT, "experiments", "grids",
                                                           "*.py"))), ids=os.path.basename)
def test_shipped_grid_files_expand_to_valid_configs(path):
    grid = load_grid(path)
    runs = expand(grid)
    assert len(runs) == len(grid.variants) * len(grid.tasks) * grid.seeds
    for r in runs:  # every variant's overrides reached its config
        v = next(v for v in grid.variants if v.name == r.variant)
        for k, want in (grid.base | v.overrides).items():
            assert functools.reduce(getattr, k.split("."), r.cfg) == want, (r.variant, k)


def test_runs_share_a_program_only_when_seed_and_hparams_differ():
    runs = expand(BUILTIN["policy-noise"], tasks=["drawer-close", "door-open"], seeds=3)
    assert len(runs) == 2 * 6 * 3 and len({r.name for r in runs}) == len(runs)
    progs = group(runs, max_runs=64)
    # the corruption rates (discretize's too) are prior params: one program per task
    assert len(progs) == 2 and all(len(p.runs) == 18 for p in progs)
    assert all(len({r.seed for r in p.runs}) == 3 for p in progs)
    assert all(len({r.cfg.prior.policy for r in p.runs}) == 6 for p in progs)
    ablation = group(expand(BUILTIN["prior-ablation"], tasks=["drawer-close"]), max_runs=64)
    # one program of the VIP-shaped variants (their removals are numbers), one of oracle(0)
    assert sorted(len(p.runs) for p in ablation) == [3, 12]
    noise = group(expand(BUILTIN["success-noise"], tasks=["drawer-close"]), 64)
    assert sorted(len(p.runs) for p in noise) == [6, 9]  # the two classifiers' weights vmap
    for name in BUILTIN:  # every built-in grid's configs validate (the learned weights load)
        assert expand(BUILTIN[name], tasks=["drawer-close"], seeds=1)
    vip = expand(load_grid(os.path.join(ROOT, "experiments", "grids", "prior_ablation_vip.py")))
    assert {r.cfg.prior.value for r in vip} == {"vip-state-door-open", "oracle(0)"}
    assert sorted(len(p.runs) for p in group(vip, max_runs=64)) == [3, 12]
    paper = expand(load_grid(os.path.join(ROOT, "experiments", "grids", "paper_state.py")),
                   tasks=["drawer-close", "door-open"])
    progs = group(paper, max_runs=64)  # per task: the 8 batched FAC variants, learned, DrQ-v2
    assert sorted(len(p.runs) for p in progs) == [3, 3, 3, 3, 24, 24]
    assert all(len({r.task for r in p.runs}) == 1 for p in progs)
    stab = expand(load_grid(os.path.join(ROOT, "experiments", "grids", "stability.py")))
    progs = group(stab, max_runs=64)  # sigma-hat vmaps; LayerNorm and the prior's form do not
    assert len(stab) == 72 and sorted(len(p.runs) for p in progs) == [6] * 12
    assert all(len({r.cfg.agent.layernorm_mlp for r in p.runs}) == 1 for p in progs)
    assert {r.cfg.agent.kl_std for r in stab} == {0.0, 0.1}
    g = load_grid(GRID)
    progs = group(expand(g), max_runs=64)  # lr is a vmapped HParam: nan-lr joins clean
    assert sorted(len(p.runs) for p in progs) == [4, 6]
    assert [len(p.runs) for p in group(expand(g), max_runs=4)] == [4, 2, 4]
    pixels = expand(g, extra={"obs_type": "pixels"})  # pixel runs batch like state runs
    assert sorted(len(p.runs) for p in group(pixels, max_runs=64, devices=2)) == [4, 6]
    # a memory cap splits a structure's programs
    assert [len(p.runs) for p in group(expand(g), 64, runs_that_fit=lambda cfg: 3)] == [
        3, 3, 3, 1]


def _summary(out):
    with open(os.path.join(out, "summary.csv")) as f:
        return list(csv.DictReader(f))


def _by_run(rows):
    by = {}
    for r in rows:
        by.setdefault(r["run"], []).append(r)
    return by


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sweep"))
    with contextlib.redirect_stdout(io.StringIO()) as said:  # as on a terminal, no bar
        first = run_grid(GRID, out, stop_after_programs=1, json_lines=False)
    assert first["programs_run"] == 1
    plan, *evals, end = said.getvalue().splitlines()
    assert plan == "sweep tiny: 10 runs, 10 to run in 2 programs (1 device)"
    assert [x.split(" | success ")[0] for x in evals] == [
        "program 1/2, 6 runs | 24 frames", "program 1/2, 6 runs | 48 frames"]
    assert re.fullmatch(r".* \| success mean \d\.\d\d, min \d\.\d\d, max \d\.\d\d \| [\d,]+ "
                        r"frames/s \| (\d+ min )?\d+ s elapsed", evals[-1]), evals[-1]
    assert end.startswith("stopped after 1 of 2 programs in ") and end.endswith("resume")
    done = {p: os.path.getmtime(p) for p in glob.glob(f"{out}/runs/*/metrics.csv")
            if os.path.exists(os.path.join(os.path.dirname(p), "status.json"))}
    assert len(done) == 6  # the 6-run program
    # the rest, stopped at a time limit after its first chunk; periodic checkpoints off, so
    # the checkpoint found is the one written at the stop
    with contextlib.redirect_stdout(io.StringIO()) as said:  # as in a pipe
        killed = run_grid(GRID, out, time_limit_s=1e-6, checkpoint_every_s=1e9)
    assert killed["programs_run"] == 0 and not killed["complete"]
    plan, row, end = map(json.loads, said.getvalue().splitlines())  # today's objects
    assert plan == {"sweep": "tiny", "runs": 10, "missing": 4, "programs": 1, "devices": 1}
    assert row.keys() == {"program", "frames", "eval_success_rate", "wall_time_s"}
    assert row["frames"] == 24 and len(row["eval_success_rate"]) == 4
    assert end["programs_run"] == 0 and end["complete"] is False
    assert len(glob.glob(f"{out}/programs/*/checkpoint.npz")) == 1
    last = run_grid(GRID, out, progress=False)
    assert last["programs_run"] == 1
    assert {p: os.path.getmtime(p) for p in done} == done  # finished runs untouched
    assert not glob.glob(f"{out}/programs/*/checkpoint.npz")
    return out


def test_sweep_outputs_exist_and_parse(tiny_sweep):
    out = tiny_sweep
    rows = _summary(out)
    by = _by_run(rows)
    assert len(by) == 10 and all([r["frames"] for r in v] == ["24", "48"] for v in by.values())
    for name in by:
        for f in ("config.json", "metrics.csv", "status.json", "success.png"):
            assert os.path.exists(os.path.join(out, "runs", name, f)), (name, f)
    assert os.path.getsize(os.path.join(out, "tiny.png")) > 10_000
    report = open(os.path.join(out, "report.md")).read()
    assert "| clean |" in report and "runs per device-hour" in report and "nan_lr" in report


def test_plot_runs_draws_from_metrics_and_only_warns_on_failure(tiny_sweep, tmp_path, capsys):
    from fac_jax.sweep.execute import plot_runs

    runs = [r for r in expand(load_grid(GRID)) if r.name == "drawer-open--clean--s1"]
    out = str(tmp_path)
    d = os.path.join(out, "runs", runs[0].name)
    os.makedirs(d)
    with open(os.path.join(tiny_sweep, "runs", runs[0].name, "metrics.csv")) as f:
        good = f.read()
    with open(os.path.join(d, "metrics.csv"), "w") as f:
        f.write(good)
    plot_runs(out, runs)
    assert os.path.getsize(os.path.join(d, "success.png")) > 1000
    assert os.path.getsize(os.path.join(d, "terms.png")) > 1000
    with open(os.path.join(d, "metrics.csv"), "w") as f:  # rows without the columns plotted
        f.write("frames,what\n1,2\n")
    plot_runs(out, runs)  # warns, does not raise
    assert "no plots for drawer-open--clean--s1" in capsys.readouterr().err


def test_seeds_differ_identical_configs_agree_divergence_stays_apart(tiny_sweep):
    by = _by_run(_summary(tiny_sweep))
    a, b = by["drawer-open--clean--s1"], by["drawer-open--clean_copy--s1"]
    for ra, rb in zip(a, b):
        assert all(ra[k] == rb[k] for k in NUMERIC)
    assert a[-1]["critic_loss"] != by["drawer-open--clean--s2"][-1]["critic_loss"]
    # one program, each run its own rate: invert(0) is the clean prior, invert(0.5) is not
    inv0, inv5 = by["drawer-open--invert(0)--s1"], by["drawer-open--invert(0.5)--s1"]
    for r0, rc in zip(inv0, a):
        np.testing.assert_allclose([float(r0[k]) for k in NUMERIC],
                                   [float(rc[k]) for k in NUMERIC], rtol=1e-4, atol=1e-6)
    assert inv0[-1]["l_reg"] != inv5[-1]["l_reg"]
    for name, rows in by.items():
        failed = "nan_lr" in name
        assert {r["status"] for r in rows} == {"failed" if failed else "done"}, name
        if not failed:
            assert np.isfinite([float(r["critic_loss"]) for r in rows[1:]]).all(), name


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _processes(args_of, n: int = 2, devices: int = 2, timeout: int = 1200):
    """`fac sweep` in n jax.distributed processes on this machine, each with `devices` fake CPU
    devices; args_of(i) -> process i's arguments. Returns the finished processes."""
    env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={devices}",
               PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    coord = f"localhost:{_free_port()}"
    procs = [subprocess.Popen([sys.executable, "-m", "fac_jax.cli", "sweep", *args_of(i),
                               "--coordinator", coord, "--num-processes", str(n),
                               "--process-id", str(i)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for i in range(n)]
    for p in procs:
        p.stdout_text, p.stderr_text = p.communicate(timeout=timeout)
    return procs


def test_two_processes_of_two_fake_devices_give_the_one_device_results(tiny_sweep, tmp_path):
    """Sharding over 2 fake CPU devices, and a multi-process (jax.distributed) sweep splitting
    every program between 2 processes, reproduce the one-device sweep."""
    out2 = str(tmp_path / "sharded")
    procs = _processes(lambda i: [os.path.join(ROOT, "tests", "data", "tiny_grid_seed_pairs.py"),
                                  "--out", out2])
    for p in procs:
        assert p.returncode == 0, p.stderr_text[-3000:]
    info = json.load(open(os.path.join(out2, "sweep.json")))
    assert info["processes"] == 2 and len(info["devices"]) == 2
    shares = {json.load(open(f))["process"] for f in glob.glob(f"{out2}/runs/*/status.json")}
    assert shares == {0, 1}  # both processes trained runs
    one, two = _by_run(_summary(tiny_sweep)), _by_run(_summary(out2))
    assert len(two) == 6 and set(two) < set(one)
    for name in two:
        if "nan_lr" in name:
            assert {r["status"] for r in two[name]} == {"failed"}
            continue
        for r1, r2 in zip(one[name], two[name], strict=True):
            x1 = np.array([float(r1[k]) for k in NUMERIC])
            x2 = np.array([float(r2[k]) for k in NUMERIC])
            np.testing.assert_allclose(x1, x2, rtol=1e-3, atol=1e-5, err_msg=name)


def test_multi_process_input_is_checked_before_compiling(tmp_path):
    from fac_jax.sweep import processes
    from fac_jax.sweep.programs import share

    with pytest.raises(ValueError, match="all of --coordinator"):
        processes.initialize("localhost:1234", None, 0)
    with pytest.raises(ValueError, match="HOST:PORT"):
        processes.initialize("localhost", 2, 0)
    with pytest.raises(ValueError, match=r"--process-id must be in \[0, 2\)"):
        processes.initialize("localhost:1234", 2, 2)
    prog = group(expand(load_grid(GRID)), max_runs=64)[0]
    parts = [share(prog, i, 4) for i in range(4)]
    assert [len(p.runs) for p in parts] == [2, 2, 1, 1]
    assert sum((p.runs for p in parts), ()) == prog.runs and len({p.id for p in parts}) == 4
    assert share(prog, 6, 7) is None and share(prog, 0, 1) is prog
    # an --out that is not one shared folder: every process says so, nothing runs
    procs = _processes(lambda i: [GRID, "--out", str(tmp_path / f"host{i}")], devices=1,
                       timeout=300)
    for p in procs:
        assert p.returncode == 2 and "shared filesystem" in p.stderr_text, p.stderr_text[-2000:]
    assert not glob.glob(str(tmp_path / "host*" / "runs"))


def _finished(out):
    return {os.path.basename(os.path.dirname(p)) for p in glob.glob(f"{out}/runs/*/status.json")}


def test_one_process_per_program_gives_the_one_sweep_runs(tiny_sweep, tmp_path, capsys):
    """`fac sweep --program K`, K over --list-programs' list, finishes the runs one sweep does
    (program K's only per call; a finished program is skipped, nothing retrained)."""
    from fac_jax.sweep.run import list_programs

    out = str(tmp_path / "loop")
    listing = list_programs(GRID, out)
    assert [(p["index"], p["runs"], p["missing"]) for p in listing["list"]] == [(0, 6, 6),
                                                                                (1, 4, 4)]
    capsys.readouterr()
    assert cli.main(["sweep", GRID, "--out", out, "--program", "1"]) == 0
    end = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert end["complete"] and end["runs_missing"] == 6  # program 0's runs
    names = {r.name for r in expand(load_grid(GRID))}
    second = {n for n in names if "invert" in n}  # the prior program's runs
    assert _finished(out) == second
    after = list_programs(GRID, out)["list"]
    assert [p["missing"] for p in after] == [6, 0]
    wall = json.load(open(glob.glob(f"{out}/runs/*invert*/status.json")[0]))
    # expected wall time: known once a program of its method and size (or smaller) finished
    assert [p["expected_s"] for p in listing["list"]] == [None, None]
    assert after[1]["expected_s"] == round(wall["program_wall_time_s"], 1)
    # a 6-run program, none of that size finished: at least the 4-run one's (a lower bound)
    assert listing["list"][0]["method"] == listing["list"][1]["method"]
    assert after[0]["expected_s"] == after[1]["expected_s"]
    kept = {p: os.path.getmtime(p) for p in glob.glob(f"{out}/runs/*invert*/metrics.csv")}
    for k in range(listing["programs"]):
        assert cli.main(["sweep", GRID, "--out", out, "--program", str(k)]) == 0
    assert _finished(out) == names
    assert {p: os.path.getmtime(p) for p in kept} == kept
    one, loop = _by_run(_summary(tiny_sweep)), _by_run(_summary(out))  # written by the last call
    assert set(loop) == set(one)
    for name in one:
        assert [r["status"] for r in loop[name]] == [r["status"] for r in one[name]], name
        if "nan_lr" not in name:
            np.testing.assert_allclose([[float(r[k]) for k in NUMERIC] for r in loop[name]],
                                       [[float(r[k]) for k in NUMERIC] for r in one[name]],
                                       rtol=1e-4, atol=1e-6, err_msg=name)


def test_outputs_only_rewrites_the_outputs_of_finished_runs_and_runs_nothing(tiny_sweep,
                                                                            tmp_path, capsys):
    import shutil

    out = str(tmp_path / "copy")
    shutil.copytree(tiny_sweep, out)
    want = _summary(tiny_sweep)
    for name in ("summary.csv", "report.md", "tiny.png"):
        os.remove(os.path.join(out, name))
    runs = {p: os.path.getmtime(p) for p in glob.glob(f"{out}/runs/*/*")}
    plan = os.path.join(out, "sweep.json")  # as a GPU that ran the runs wrote it
    json.dump(json.load(open(plan)) | {"devices": ["cuda:0"]}, open(plan, "w"))
    assert cli.main(["sweep", GRID, "--out", out, "--outputs-only"]) == 0
    assert json.load(open(plan))["devices"] == ["cuda:0"]
    assert _summary(out) == want
    assert os.path.exists(os.path.join(out, "tiny.png"))
    assert "Runs finished: 10 of 10" in open(os.path.join(out, "report.md")).read()
    assert {p: os.path.getmtime(p) for p in glob.glob(f"{out}/runs/*/*")} == runs
    assert not glob.glob(f"{out}/*.tmp") and not glob.glob(f"{out}/runs/*/*.tmp")
    capsys.readouterr()
    assert cli.main(["sweep", GRID, "--out", out, "--outputs-only", "--program", "0"]) == 2
    assert "--outputs-only runs no program" in capsys.readouterr().err


@pytest.mark.parametrize("bad, says", [("2", "this sweep has 2 programs"),
                                       ("0:3", "this sweep has 2 programs"),
                                       ("1:1", "0 <= A < B"), ("-1", "K >= 0"),
                                       ("one", "takes K, A:B"), ("0,1,0", "twice"),
                                       ("1,x", "takes K, A:B")])
def test_bad_program_is_one_line_before_any_compile(tmp_path, capsys, bad, says):
    out = str(tmp_path / "o")
    assert cli.main(["sweep", GRID, "--out", out, "--program", bad]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and err.startswith("fac sweep: error: --program") and "\n" not in err
    assert not os.path.exists(os.path.join(out, "runs"))


def test_program_selection_keeps_the_order_given_and_checks_every_index():
    from fac_jax.sweep.run import program_selection
    from fac_jax.sweep.run import check_select

    assert program_selection(None) is None
    assert program_selection("3") == (3,)
    assert program_selection("5,0:2,7:9") == (5, 0, 1, 7, 8)
    assert check_select(None, 3) == (0, 1, 2)
    assert check_select((2, 0), 3) == (2, 0)
    with pytest.raises(ValueError, match="--program 3: this sweep has 3 programs"):
        check_select((0, 3), 3)


def test_a_sweeps_memory_estimates_are_kept_so_later_processes_plan_alike(tmp_path, monkeypatch):
    """The first process of a sweep keeps its per-structure memory estimates in the sweep's
    folder; a later one (a `--program K` process) plans the same programs from them without
    tracing `init` again, and a config it has not seen is estimated."""
    from fac_jax.sweep import execute
    from fac_jax.sweep.execute import MEMORY_FILE, make_mesh
    from fac_jax.sweep.run import plan

    runs, mesh = expand(load_grid(GRID)), make_mesh(None)
    first = plan(runs, mesh, 64, str(tmp_path), write=True)
    kept = json.loads((tmp_path / MEMORY_FILE).read_text())
    assert len(kept) == 2 and all(v["total_bytes"] > 0 for v in kept.values())

    def traced(cfg):
        raise AssertionError("traced init again")

    monkeypatch.setattr(execute, "run_memory_bytes", traced)
    again = plan(runs, mesh, 64, str(tmp_path))
    assert [(p.id, [r.name for r in p.runs]) for p in again] == \
        [(p.id, [r.name for r in p.runs]) for p in first]
    with pytest.raises(AssertionError, match="traced init again"):
        plan(runs, mesh, 64, str(tmp_path / "other"))  # nothing kept there

