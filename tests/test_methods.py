"""The registry of methods (`fac_jax.methods`): every method has what `fac train` and `fac sweep`
need, and an unknown name is a one-line error naming the known ones before anything compiles."""

import csv
import dataclasses
import json
import os
import subprocess
import sys

import pytest

from fac_jax import config as C
from fac_jax import methods as M
from fac_jax.sweep import Grid, Variant, expand, group


@pytest.mark.parametrize("name", list(M.METHODS))
def test_every_method_has_what_the_sweep_needs(name):
    m = M.METHODS[name]
    assert m.name == name and m.runs in (M.BATCHED, M.OWN_FOLDER) and m.description
    assert callable(M.entry(m.sweep))
    assert m.cli is None or callable(M.entry(m.cli))
    cfg = M.train_config(name)
    C.validate(cfg)
    if m.runs == M.OWN_FOLDER:
        own = M.entry(m.own_config)(cfg, {})
        text = M.entry(m.config_json)(own)
        assert isinstance(text, str) and text.startswith("{")
    # a one-task, two-seed grid of it expands (or leaves it out, off its obs types) and groups
    grid = Grid("one", (Variant(name, method=name),), tasks=("drawer-close",), seeds=2, frames=48,
                base={"impl": "cpu"})
    runs = expand(grid)
    assert [r.method for r in runs] == [name, name]
    progs = group(runs, 64)
    assert [len(p.runs) for p in progs] == ([1, 1] if m.runs == M.OWN_FOLDER else [2])
    assert all(p.method == name for p in progs)
    if "pixels" not in m.obs_types:
        assert expand(grid, extra={"obs_type": "pixels"}) == []


def test_methods_start_from_their_own_defaults():
    assert M.train_config("fac") == C.TrainConfig()
    assert M.train_config("fac", "no-value-prior") == C.preset("no-value-prior")
    d = M.train_config("drqv2")
    assert (d.agent.reward, d.prior.policy, d.agent.layernorm_mlp) == ("env", "none", False)
    assert M.train_config("bc").agent.pretrain_demos > 0  # BC without demos clones nothing
    assert "drqv2" not in C.PRESETS  # one name, one place: a method, not also a preset


def test_an_unknown_method_is_one_error_naming_the_known_ones():
    with pytest.raises(ValueError, match=r"variant 'x': unknown method 'sac'; known: fac, "):
        expand(Grid("bad", (Variant("x", method="sac"),), tasks=("drawer-close",)))
    with pytest.raises(ValueError, match="brax-ppo"):
        M.get("sac")
    # `fac train --method NAME` says so before JAX loads: one line, exit 2
    code = ("import sys; from fac_jax import cli; rc = cli.main(['train', '--method', 'sac']); "
            "assert 'jax' not in sys.modules, 'jax loaded'; sys.exit(rc)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 2, p.stderr
    assert p.stderr.strip().splitlines() == [
        f"fac train: error: unknown method 'sac'; known: {', '.join(M.METHODS)}"]


def test_fac_train_refuses_sweep_only_methods_and_presets_of_other_methods(capsys):
    from fac_jax import cli

    assert cli.main(["train", "--method", "prior"]) == 2
    assert "runs in sweeps only" in capsys.readouterr().err
    assert cli.main(["train", "--method", "drqv2", "--preset", "no-value-prior"]) == 2
    assert "--preset names FAC's config presets" in capsys.readouterr().err


def test_register_method_checks_what_it_is_given():
    with pytest.raises(ValueError, match="registered already"):
        M.register_method(M.METHODS["fac"])
    own = M.Method("mine", runs=M.OWN_FOLDER, sweep="fac_jax.brax_train:sweep_program")
    with pytest.raises(ValueError, match="own_config and config_json"):
        M.register_method(own)
    with pytest.raises(ValueError, match="runs must be"):
        M.register_method(dataclasses.replace(own, runs="chunked"))
    assert "mine" not in M.METHODS


def test_summary_readers_take_committed_kind_columns_and_todays_method(tmp_path):
    """summary.csv names a run's method in `method`; the committed ones (results/) say `kind`:
    the readers give the same tables from both."""
    from experiments import collapses
    from experiments import paper_table as pt
    from fac_jax.sweep.report import SUMMARY_FIELDS

    assert "method" in SUMMARY_FIELDS and "kind" not in SUMMARY_FIELDS
    old = os.path.join(os.path.dirname(__file__), "..", "results", "cpu", "policy-noise")
    with open(os.path.join(old, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    assert rows and "kind" in rows[0]
    new = [{("method" if k == "kind" else k): v for k, v in r.items()} for r in rows]
    with open(tmp_path / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, list(new[0]))
        w.writeheader()
        w.writerows(new)
    assert collapses.table(str(tmp_path)) == collapses.table(old)
    assert pt.to_runs(new, "summary") == pt.to_runs(rows, "summary")


def test_fac_bench_train_takes_a_method(capsys):
    from fac_jax import cli

    assert cli.main(["bench", "train", "--method", "drqv2", "--preset", "real-robot"]) == 2
    assert "--preset names FAC's config presets" in capsys.readouterr().err
    assert cli.main(["bench", "train", "--method", "brax-sac"]) == 2
    assert "times the methods that train a TrainConfig" in capsys.readouterr().err


# a baseline of its own: one module (these three functions) and one registration
def toy_config(cfg, overrides):
    return {"task": cfg.task, "seed": cfg.seed, "frames": cfg.frames,
            "rate": overrides.get("toy.rate", 0.0)}


def toy_json(own):
    return json.dumps(own, sort_keys=True)


def toy_program(prog, out, mesh, **_):
    from fac_jax import run_files
    from fac_jax.sweep.execute import finish, run_dir

    for r in prog.runs:
        rows = [{"frames": r.own["frames"], "eval_success_rate": r.own["rate"],
                 "eval_return": 0.0, "wall_time_s": 1.0}]
        run_files.write_rows(os.path.join(run_dir(out, r), "metrics.csv"), rows)
        finish(dataclasses.replace(prog, runs=(r,)), out, [r], {r.name: rows}, [True], 1.0,
               mesh)
    return True


def test_a_new_baseline_is_one_module_and_one_registration(tmp_path, monkeypatch):
    from fac_jax.sweep import run_grid

    monkeypatch.setattr(M, "METHODS", dict(M.METHODS))  # the registration ends with the test
    M.register_method(M.Method("toy", runs=M.OWN_FOLDER, sweep="test_methods:toy_program",
                               own_config="test_methods:toy_config",
                               config_json="test_methods:toy_json", own_fields=("toy",),
                               obs_types=("state",), description="a constant"))
    grid = Grid("toy", (Variant("toy", method="toy", overrides={"toy.rate": 0.5}),
                        Variant("fac")),
                tasks=("drawer-close",), seeds=2, frames=48)
    assert [(p.method, len(p.runs)) for p in group(expand(grid), 64)] == [
        ("toy", 1), ("toy", 1), ("fac", 2)]
    grid = dataclasses.replace(grid, variants=grid.variants[:1])
    assert run_grid(grid, str(tmp_path), progress=False)["complete"]
    with open(tmp_path / "runs" / "drawer-close--toy--s2" / "config.json") as f:
        assert json.load(f) == {"task": "drawer-close", "seed": 2, "frames": 48, "rate": 0.5}
    with open(tmp_path / "summary.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["method"], r["seed"], r["eval_success_rate"]) for r in rows] == [
        ("toy", "1", "0.5"), ("toy", "2", "0.5")]
