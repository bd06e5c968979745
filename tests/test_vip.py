"""The VIP value prior: its objective learns progress (state and pixels), its data, its
training command and record, and `fac train` without its weights."""

import jax
import numpy as np
import pytest

import mjx_envs
import priors


def test_vip_learns_a_value_that_rises_along_successful_episodes(tmp_path):
    from flax import serialization

    from priors import vip
    rng = np.random.default_rng(0)
    episodes = []
    for _ in range(16):  # the "hand" walks from a random start to a fixed goal in 20 steps
        start, goal = rng.uniform(-1, 1, 39), np.full(39, 0.5)
        w = np.linspace(0, 1, 20)[:, None]
        episodes.append(((1 - w) * start + w * goal + 0.01 * rng.normal(size=(20, 39))
                         ).astype(np.float32))
    params, goals, loss = vip.fit_phi({mjx_envs.task_id("drawer-open"): episodes}, False,
                                    steps=300, batch=64, lr=1e-3)
    assert np.isfinite(loss)
    path = tmp_path / "vip.msgpack"
    path.write_bytes(serialization.msgpack_serialize(
        {"phi": serialization.to_state_dict(params), "goals": np.asarray(goals), "pixels": False}))
    prior = priors.make_value(f"vip:{path}")
    ep = episodes[0]
    v = np.asarray(priors.value(prior, priors.prior_input(ep, "drawer-open")))
    assert np.corrcoef(np.arange(20), v)[0, 1] > 0.9  # closer to the goal, higher value
    tid = mjx_envs.task_id("drawer-open")
    rank = vip.progress_ranking(prior, {tid: episodes[:4]})["drawer-open"]
    assert rank["episodes"] == 4 and rank["spearman"] > 0.9 and rank["end_above_start"] == 1.0
    backwards = vip.progress_ranking(prior, {tid: [e[::-1] for e in episodes[:4]]})
    assert backwards["drawer-open"]["spearman"] < -0.9 and backwards["drawer-open"]["rises"] < 0.5
    # batches that split episodes and pad the last one give the same numbers
    for b in (32, 7):
        again = vip.progress_ranking(prior, {tid: [e[::-1] for e in episodes[:4]]}, batch=b)
        for k in ("spearman", "end_above_start", "rises"):
            assert again["drawer-open"][k] == pytest.approx(backwards["drawer-open"][k], abs=1e-6)
    with pytest.raises(ValueError, match="no weights"):
        priors.make_value(f"vip:{tmp_path / 'nope'}")
    assert priors.make_value(f"vip:{path}", "drawer-open-v3").name == "vip"
    with pytest.raises(ValueError, match="no goal for door-open .trained on drawer-open"):
        priors.make_value(f"vip:{path}", "door-open")


def test_phi_blocks_are_a_convolution_whose_stride_is_its_size():
    from jax import lax

    from priors.learned import blocks
    x = jax.random.normal(jax.random.key(0), (2, 84, 84, 3))
    w = jax.random.normal(jax.random.key(1), (7, 7, 3, 5))
    conv = lax.conv_general_dilated(x, w, (7, 7), "VALID",
                                    dimension_numbers=("NHWC", "HWIO", "NHWC"))
    mine = blocks(x, 7) @ w.reshape(-1, 5)
    assert mine.shape == conv.shape == (2, 12, 12, 5)
    np.testing.assert_allclose(mine, conv, rtol=1e-4, atol=1e-4)


def test_pixel_vip_learns_a_value_that_rises_as_a_square_nears_its_goal():
    from priors import vip
    from priors.learned import vip_value
    rng = np.random.default_rng(0)
    episodes = []
    for _ in range(8):  # a bright square walks from a random corner to the centre in 12 frames
        (y0, x0), frames = rng.integers(0, 70, 2), []
        for w in np.linspace(0, 1, 12):
            f = np.zeros((84, 84, 3), np.uint8)
            y, x = int((1 - w) * y0 + w * 35), int((1 - w) * x0 + w * 35)
            f[y:y + 14, x:x + 14] = 255
            frames.append(f)
        episodes.append(np.stack(frames))
    tid = mjx_envs.task_id("drawer-open")
    params, goals, loss = vip.fit_phi({tid: episodes}, True, steps=200, batch=32, lr=1e-3)
    assert np.isfinite(loss)
    rank = vip.progress_ranking(vip_value(params, goals, True), {tid: episodes})["drawer-open"]
    assert rank["spearman"] > 0.8 and rank["end_above_start"] == 1.0, rank


def test_vip_held_out_episodes_carry_their_states_and_the_oracle_ranks_them_by_progress():
    from priors import vip
    train, held = vip.collect_episodes("drawer-close", "expert", 2, False, 0, held_out=3)
    assert len(train) == 2 and len(held) == 3  # the expert solves every reset
    for o, st in train + held:
        np.testing.assert_array_equal(o, st)  # state obs: the observation is the state
    assert not any(np.array_equal(a[0][0], b[0][0]) for a in train for b in held)
    states = [st for _, st in held]
    rank = vip.progress_ranking(priors.make_value("oracle"), {mjx_envs.task_id("drawer-close"):
                                                               states})["drawer-close"]
    assert rank["episodes"] == len(states) and rank["spearman"] > 0.8, rank


def test_vip_cli_refuses_bad_input_before_collecting(tmp_path, capsys):
    from priors import vip
    for argv, msg in ((["--tasks", "nope"], "unknown task"), (["--source", "nope"], "nope"),
                      (["--steps", "0"], ">= 1")):
        with pytest.raises(SystemExit):
            vip.main(argv + ["--out", str(tmp_path / "v.msgpack")])
        assert msg in capsys.readouterr().err
    assert not (tmp_path / "v.msgpack").exists()


def test_fac_train_without_the_pixel_vip_weights_fails_in_one_line(tmp_path, monkeypatch, capsys):
    """`fac train --prior.value vip` where priors/weights/vip.msgpack is missing: exit 2 and one
    line naming the training command, when the config is resolved (no env, no compile)."""
    import priors
    from fac_jax import cli

    monkeypatch.setattr(priors, "WEIGHTS", str(tmp_path / "weights"))  # none shipped
    monkeypatch.chdir(tmp_path)
    assert cli.main(["train", "--prior.value", "vip", "--frames", "1000"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "python -m priors.vip --obs-type pixels" in err, err
    assert not any(tmp_path.iterdir())  # nothing written


def test_vip_record_names_the_shipped_path_not_the_machines_folder(tmp_path, capsys):
    import json

    from priors import vip
    out = tmp_path / "vip-x.msgpack"
    vip.main(["--tasks", "drawer-close", "--source", "expert", "--episodes", "2",
              "--eval-episodes", "2", "--steps", "2", "--out", str(out)])
    capsys.readouterr()
    record = json.loads((tmp_path / "vip-x.json").read_text())
    assert record["out"] == "priors/weights/vip-x.msgpack"
    assert "--out priors/weights/vip-x.msgpack" in record["command"]
    assert str(tmp_path) not in json.dumps(record) and out.exists()
