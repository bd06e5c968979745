"""The `weak` policy prior (`priors.weak`) and its calibration (`priors.calibrate`)."""

import json

import pytest

import mjx_envs
import priors


def test_weak_prior_is_each_tasks_calibrated_level_and_refuses_what_it_lacks(tmp_path):
    from priors.weak import load_table, target_rate, weak_spec

    table = load_table(priors.weights_path("weak.json"))
    assert set(table["tasks"]) == set(mjx_envs.TASKS)  # the shipped record covers every task
    for task, row in table["tasks"].items():
        p = priors.make_policy("weak", task)
        assert p.name == f"weak[expert+discretize+uniform({row['p']:g})]"
        assert float(p.params["p"]) == pytest.approx(row["p"])
        assert row["rate_episodes"] >= 50 and 0 <= row["rate"] <= 1
        assert row["target"] == target_rate(task) and row["p"] < 1  # never random actions
    assert priors.make_policy("weak+invert(0.2)", "hammer").name.endswith("]+invert(0.2)")
    path = tmp_path / "weak.json"
    path.write_text(json.dumps({"tasks": {"hammer": {"p": 0.6}}}))
    assert target_rate("hammer") == 0.15 and target_rate("reach") == 0.10
    assert weak_spec("hammer-v3", str(path)) == "expert+discretize+uniform(0.6)"
    for task, where, msg in [(None, path, "calibrated per task"),
                             ("door-open", path, "not calibrated for 'door-open'"),
                             ("hammer", tmp_path / "none.json", "priors.calibrate")]:
        with pytest.raises(ValueError, match=msg):
            weak_spec(task, str(where))
    with pytest.raises(ValueError, match="calibrated per task"):
        priors.make_policy("weak")


def test_calibration_picks_the_weakest_informative_level():
    from priors.calibrate import choose

    levels = (0.3, 0.5, 0.7, 1.0)
    assert choose(levels, [1.0, 0.6, 0.1, 0.0], target=0.1, tolerance=0.05) == (0.7, True)
    assert choose(levels, [1.0, 0.6, 0.1, 0.0], target=0.6, tolerance=0.05) == (0.5, True)
    # random actions alone succeed more often than the target: as weak as random, not weaker
    assert choose(levels, [1.0, 0.6, 0.25, 0.2], target=0.0, tolerance=0.05) == (0.7, True)
    # no level below random is weak enough: the weakest one, never random itself
    assert choose(levels, [1.0, 0.6, 0.3, 0.0], target=0.0, tolerance=0.05) == (0.7, False)
    # a lucky level in a non-monotonic search is not the choice: every level after it must hold
    levels = (0.3, 0.5, 0.7, 0.9, 1.0)
    assert choose(levels, [0.5, 0.04, 0.2, 0.0, 0.0], target=0.0, tolerance=0.05) == (0.9, True)


def test_rates_carry_a_wilson_interval_and_the_trainings_action_repeat():
    from fac_jax import TrainConfig
    from priors.rates import ACTION_REPEAT, wilson_interval

    assert ACTION_REPEAT == TrainConfig().action_repeat
    lo, hi = wilson_interval(0, 10)
    assert lo == 0 and abs(hi - 0.2775) < 1e-3
    lo, hi = wilson_interval(5, 10)
    assert abs(lo - 0.2366) < 1e-3 and abs(hi - 0.7634) < 1e-3
    assert wilson_interval(200, 200)[1] == 1.0 and wilson_interval(100, 200)[1] < 0.57
    with pytest.raises(ValueError, match="at least one episode"):
        wilson_interval(0, 0)


def test_one_rate_of_per_episode_success_flags():
    import numpy as np

    from priors.rates import rate_of, rate_record, wilson_interval

    won = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]], np.float32)
    np.testing.assert_allclose(rate_of(won), [0.5, 0.0])  # per run: the last axis
    assert rate_of(won[0]) == 0.5 and isinstance(rate_of(won[0]), float)
    assert rate_record(np.array([True, False, True, True, False])) == {
        "rate": 0.6, "ci95": list(wilson_interval(3, 5)), "episodes": 5}


def test_calibration_writes_a_resumable_record(tmp_path, capsys):
    from priors.calibrate import main

    out = tmp_path / "weak.json"
    with pytest.raises(SystemExit):
        main(["--tasks", "hammer", "--levels", "0.5", "0.9", "--out", str(out)])
    assert "ending at 1" in capsys.readouterr().err and not out.exists()
    args = ["--tasks", "drawer-close", "--levels", "0.5", "1", "--episodes", "4",
            "--check-episodes", "4", "--out", str(out)]
    main(args)
    row = json.loads(out.read_text())["tasks"]["drawer-close"]
    assert row["p"] == 0.5 and set(row["search"]) == {"0.5", "1.0"}
    assert row["target"] == 0.1 and row["rate_episodes"] == 4 and row["action_repeat"] == 2
    lo, hi = row["rate_ci95"]
    assert lo <= row["rate"] <= hi and row["checks"][-1]["p"] == row["p"]
    capsys.readouterr()
    main(args)  # done already: skipped, the record kept
    assert capsys.readouterr().out == ""
    assert json.loads(out.read_text())["tasks"]["drawer-close"] == row
