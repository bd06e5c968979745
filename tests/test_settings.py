"""fac_jax.settings: one spelling of config fields for every entry point (no JAX needed); the
values are checked where the config is used."""

import dataclasses

import pytest

from fac_jax.config import TrainConfig
from fac_jax.settings import overrides, settle


def test_flags_and_set_items_merge_into_one_config():
    base = TrainConfig(frames=50_000)
    cfg = settle(base, ["--agent.hidden-dim", "256", "--task", "door-open"],
                 ["agent.kl_std=0.1", "agent.hidden_dim=256"], "t")
    assert (cfg.agent.hidden_dim, cfg.agent.kl_std, cfg.task, cfg.frames) == (
        256, 0.1, "door-open", 50_000)
    assert settle(base, [], [], "t") == base
    assert overrides([], ["num_envs=8"], base, "t") == {"num_envs": 8}


def test_disagreeing_or_bad_settings_fail_before_anything_runs():
    with pytest.raises(ValueError, match="disagree"):
        settle(TrainConfig(), ["--agent.hidden-dim", "256"], ["agent.hidden_dim=512"], "t")
    with pytest.raises(ValueError, match="unknown config field"):
        settle(TrainConfig(), [], ["agent.no_such=1"], "t")
    with pytest.raises(SystemExit):  # tyro: an unknown flag
        settle(TrainConfig(), ["--agent.no-such", "1"], [], "t")
    with pytest.raises(ValueError, match="--obs is now --obs-type"):  # a renamed field
        settle(TrainConfig(), ["--obs", "pixels"], [], "t")
    with pytest.raises(ValueError, match="'obs'; it is now 'obs_type'"):
        settle(TrainConfig(), [], ["obs=pixels"], "t")


def test_settle_sets_values_and_their_use_checks_them(tmp_path, capsys):
    """settle applies a value as given; `fac train` checks it (make_train, first) before
    anything is built or compiled, and before the run's folder is made."""
    from fac_jax import cli
    from fac_jax.train import make_train

    assert settle(TrainConfig(), ["--task", "nope"], [], "t").task == "nope"
    out = tmp_path / "run"
    assert cli.main(["train", "--task", "nope", "--no-video", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fac train: error: unknown task 'nope'") and "\n" not in err, err
    assert not out.exists()
    with pytest.raises(TypeError, match="make_train takes a fac_jax.config.TrainConfig"):
        make_train(dataclasses.asdict(TrainConfig()))


@pytest.mark.parametrize("script", ["eval_probe", "lazy_reset_bench", "determinism"])
def test_experiment_scripts_take_the_same_settings(script, capsys):
    import importlib

    main = importlib.import_module(f"experiments.{script}").main
    with pytest.raises(SystemExit) as e:
        main(["--task", "drawer-close", "--agent.hidden-dim", "64", "--set",
              "agent.hidden_dim=32"])
    assert e.value.code == 2 and "disagree" in capsys.readouterr().err


def test_a_run_config_written_by_older_code_still_matches(tmp_path):
    """Resuming compares config.json as today's config: renamed fields and fields added since
    (at their defaults) match; a changed value or a field that no longer exists does not."""
    import json

    from fac_jax.run_files import config_json, same_config

    text = config_json(TrainConfig())
    old = json.loads(text)
    old["obs"] = old.pop("obs_type")
    del old["agent"]["encoder_conv"]
    path = tmp_path / "config.json"
    for d, same in [(old, True), ({**old, "seed": old["seed"] + 1}, False),
                    ({**old, "gone": 1}, False), (json.loads(text), True)]:
        path.write_text(json.dumps(d))
        assert same_config(str(path), text) is same
    other = json.dumps({"algo": "ppo", "num_timesteps": 100})  # another config kind (Brax's)
    path.write_text(other)
    assert same_config(str(path), other)
    assert not same_config(str(path), json.dumps({"algo": "ppo", "num_timesteps": 200}))


def test_an_occupied_out_or_a_resume_without_checkpoint_fails_before_any_env(tmp_path,
                                                                            monkeypatch):
    """`fac train` into a folder that holds a run (or --resume of one without a checkpoint)
    is refused before `make_train` builds envs, and leaves the folder as it was."""
    from fac_jax import runner

    def built(*a, **k):
        raise AssertionError("make_train ran")

    monkeypatch.setattr(runner, "make_train", built)
    (tmp_path / "checkpoint.npz").write_bytes(b"x")
    with pytest.raises(FileExistsError, match="holds a run; pass --resume"):
        runner.train_to_dir(TrainConfig(), str(tmp_path))
    with pytest.raises(FileNotFoundError, match="--resume: no checkpoint"):
        runner.train_to_dir(TrainConfig(), str(tmp_path / "new"), resume=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checkpoint.npz"]


def test_a_sweep_rewrites_config_json_whole_for_processes_beside_it(tmp_path, monkeypatch):
    """A program's process replaces its runs' config.json (a new file moved in): a process
    beside it that checks every run's config.json (programs started side by side) reads the
    old file or the new one, never a truncated one; a config.json that is not JSON is a clear
    error naming it."""
    import os

    from fac_jax.run_files import same_config
    from fac_jax.sweep import execute, expand, group, load_grid

    grid = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "tiny_grid.py")
    prog = group(expand(load_grid(grid)), 100)[0]
    monkeypatch.setattr(execute.M, "entry", lambda fn: lambda *a, **k: True)  # no training
    readers = []
    for r in prog.runs:
        os.makedirs(execute.run_dir(str(tmp_path), r))
        path = os.path.join(execute.run_dir(str(tmp_path), r), "config.json")
        with open(path, "w") as f:
            f.write("{}")
        readers.append((open(path), path, execute.run_config_json(r)))
    assert execute.run_program(prog, str(tmp_path), execute.make_mesh())
    for f, path, text in readers:
        with f:
            assert f.read() == "{}"  # the reader's file was not rewritten in place
        assert same_config(path, text)
    with open(path, "w") as f:
        f.write('{"seed": ')  # as a reader of an in-place rewrite could see it
    with pytest.raises(ValueError, match="config.json is not a run's config"):
        same_config(path, text)
