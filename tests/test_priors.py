import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
import priors

N = 20_000


def _inp(task="drawer-open", n=N, seed=0):
    rng = np.random.default_rng(seed)
    state = rng.uniform(-0.5, 1.0, (n, mjx_envs.OBS_SIZE)).astype(np.float32)
    return priors.prior_input(state, task, env_success=rng.uniform(size=n) < 0.5)


@pytest.mark.parametrize("task", mjx_envs.TASKS)
def test_expert_matches_metaworld_policy(task):
    from fac_jax.demo import scripted_policy
    inp = _inp(task, n=200, seed=1)
    ours, _ = jax.jit(priors.act)(priors.make_policy("expert", task), inp, (), jax.random.key(0))
    ref = scripted_policy(task)
    theirs = np.stack([np.clip(ref.get_action(s.astype(np.float64)), -1, 1)
                       for s in np.asarray(inp.state)])
    np.testing.assert_allclose(np.asarray(ours), theirs, atol=1e-5)


def test_corruption_rates_per_step():
    inp = _inp()
    clean, _ = priors.act(priors.make_policy("expert"), inp, (), jax.random.key(0))
    clean = np.asarray(clean)
    disc, _ = priors.act(priors.make_policy("expert+discretize"), inp, (), jax.random.key(0))
    assert set(np.unique(np.asarray(disc))) <= {-1.0, 0.0, 1.0}
    np.testing.assert_array_equal(np.asarray(disc), np.sign(clean))
    for p in (0.2, 0.5):
        inv, _ = priors.act(priors.make_policy(f"expert+invert({p})"), inp, (), jax.random.key(1))
        flipped = np.all(np.isclose(np.asarray(inv), -clean), -1) & np.any(clean != 0, -1)
        kept = np.all(np.isclose(np.asarray(inv), clean), -1)
        assert (flipped | kept).all()
        assert abs(flipped[np.any(clean != 0, -1)].mean() - p) < 0.02
        uni, _ = priors.act(priors.make_policy(f"expert+uniform({p})"), inp, (), jax.random.key(2))
        replaced = ~np.all(np.isclose(np.asarray(uni), clean), -1)  # whole rows, not dims
        assert abs(replaced.mean() - p) < 0.02


def test_discretize_with_a_rate():
    """discretize(1) acts as discretize, discretize(0) as the clean prior, discretize(p) on
    a fraction p of the steps (whole actions); all three share one param structure."""
    inp = _inp()
    act = lambda spec, k=3: np.asarray(priors.act(priors.make_policy(spec), inp, (),  # noqa: E731
                                                  jax.random.key(k))[0])
    clean, disc = act("expert"), act("expert+discretize")
    np.testing.assert_array_equal(act("expert+discretize(1)"), disc)
    np.testing.assert_array_equal(act("expert+discretize(0)"), clean)
    # the policy-noise grid's shared form (fac_jax.sweep.grids.policy_prior) at rates 0 / 1
    np.testing.assert_array_equal(act("expert+discretize(0)+uniform(0)+invert(0)"), clean)
    np.testing.assert_array_equal(act("expert+discretize(1)+uniform(0)+invert(0)"), disc)
    some = act("expert+discretize(0.5)")
    moved = np.any(disc != clean, -1)  # steps where discretizing changes the action
    hit = np.all(some == disc, -1) & moved
    assert (hit | np.all(some == clean, -1)).all()
    assert abs(hit[moved].mean() - 0.5) < 0.03
    trees = {str(jax.tree.structure(priors.make_policy(f"expert+discretize({p})").params))
             for p in (0, 0.3, 1)}
    assert len(trees) == 1
    with pytest.raises(ValueError, match="0 <= p <= 1"):
        priors.make_policy("expert+discretize(2)")


def test_corruptions_compose_and_reject_bad_specs():
    p = priors.make_policy("expert+discretize+uniform(0.2)+invert(0.5)")
    assert p.name == "expert+discretize+uniform(0.2)+invert(0.5)"
    for bad, msg in [("expert+flip(0.2)", "unknown corruption"), ("expert+uniform", "needs a"),
                     ("expert+invert(1.5)", "0 <= p <= 1"), ("oracle", "unknown policy prior")]:
        with pytest.raises(ValueError, match=msg):
            priors.make_policy(bad)


def test_noisy_success_rates():
    inp = _inp()
    truth = np.asarray(inp.env_success) > 0.5
    out = np.asarray(jax.jit(priors.success)(priors.make_success("noisy(0.017,0.099)"), inp,
                                             jax.random.key(3)))
    assert set(np.unique(out)) <= {0.0, 1.0}
    assert abs(out[~truth].mean() - 0.017) < 0.006  # false positives
    assert abs(1 - out[truth].mean() - 0.099) < 0.012  # false negatives
    gt = priors.success(priors.make_success("ground_truth"), inp, jax.random.key(0))
    np.testing.assert_array_equal(np.asarray(gt), truth.astype(np.float32))
    assert not priors.make_success("none").active
    with pytest.raises(ValueError, match="two rates"):
        priors.make_success("noisy(0.1)")


def test_oracle_value_rises_towards_goal():
    v = priors.make_value("oracle")
    s = np.zeros((3, 39), np.float32)
    s[:, 36:39] = [0.0, 0.5, 0.1]  # goal
    s[0, 4:7], s[0, 0:3] = [0.0, 0.9, 0.1], [0.0, 0.6, 0.2]   # hand away from the handle
    s[1, 4:7], s[1, 0:3] = [0.0, 0.9, 0.1], [0.0, 0.9, 0.1]   # hand at the handle
    s[2, 4:7], s[2, 0:3] = [0.0, 0.6, 0.1], [0.0, 0.6, 0.1]   # handle pulled towards the goal
    vals = np.asarray(priors.value(v, priors.prior_input(s, "drawer-open")))
    assert vals[0] < vals[1] < vals[2] <= 0
    assert np.all(np.asarray(priors.value(priors.make_value("none"),
                                          priors.prior_input(s, "drawer-open"))) == 0)


def test_plan_prior_steps_through_skills():
    plan = priors.plan.plan_policy({"drawer-open": """
        release steps 2
        move_to obj1 0 0 0.1 tol 0.01 gain 5
        grasp
    """})
    s = np.zeros((2, 39), np.float32)
    s[:, 4:7] = [0.1, 0.8, 0.1]
    s[1, 0:3] = [0.1, 0.8, 0.2]  # env 1's hand is already at the move_to target
    inp = priors.prior_input(s, "drawer-open")
    carry = priors.init_carry(plan, inp)
    act = jax.jit(priors.act)
    skills = []
    for _ in range(4):
        a, carry = act(plan, inp, carry, jax.random.key(0))
        skills.append(np.asarray(carry["skill"]))
    # release lasts 2 steps; env 1 then finishes the move at once, env 0 never gets there
    np.testing.assert_array_equal(np.stack(skills), [[0, 0], [1, 1], [1, 2], [1, 2]])
    assert np.asarray(a)[1, 3] == 1.0 and np.asarray(a)[0, 3] == -1.0
    np.testing.assert_allclose(np.asarray(a)[0, :3], np.clip(5 * np.array([0.1, 0.8, 0.2]), -1, 1))
    done = jnp.array([1.0, 0.0])
    carry = priors.reset_carry(plan, carry, inp, done)
    np.testing.assert_array_equal(np.asarray(carry["skill"]), [0, 2])


def test_plan_parse_errors():
    with pytest.raises(ValueError, match="line 2"):
        priors.plan.parse_plan("grasp\nmove_to moon 0 0 0\n")
    with pytest.raises(ValueError, match="unknown option"):
        priors.plan.parse_plan("grasp speed 3")


def test_distilled_prior_trains_saves_and_loads(tmp_path):
    import json

    from priors import distilled
    rng = np.random.default_rng(0)
    states = rng.uniform(-1, 1, (512, 39)).astype(np.float32)
    task_ids = rng.integers(0, 8, 512).astype(np.int32)
    actions = np.clip(states[:, :4] * 0.8, -1, 1) * (1 - 2 * (task_ids[:, None] % 2))
    params, loss = distilled.fit_policy(states, actions, task_ids, epochs=100, batch=128)
    assert loss < 0.04 < 0.2 < np.mean(np.square(actions))  # fits a task-dependent map
    distilled.fit_policy(states[:50], actions[:50], task_ids[:50], epochs=2)  # fewer than a batch
    with pytest.raises(ValueError, match="no training samples"):
        distilled.fit_policy(states[:0], actions[:0], task_ids[:0], epochs=1)
    path = tmp_path / "d.msgpack"
    distilled.save_params(str(path), params, {"tasks": ["drawer-open"], "final_bc_loss": loss})
    assert json.load(open(tmp_path / "d.json"))["tasks"] == ["drawer-open"]
    prior = priors.make_policy(f"distilled:{path}+invert(0.5)")
    inp = priors.PriorInput(state=jnp.asarray(states), task_id=jnp.asarray(task_ids),
                            env_success=jnp.zeros(512))
    clean, _ = priors.act(priors.make_policy(f"distilled:{path}"), inp, (), jax.random.key(0))
    assert np.mean(np.square(np.asarray(clean) - actions)) < 0.04
    noisy, _ = priors.act(prior, inp, (), jax.random.key(0))
    assert not np.allclose(np.asarray(noisy), np.asarray(clean))
    with pytest.raises(ValueError, match="no weights"):
        priors.make_policy(f"distilled:{tmp_path / 'missing.msgpack'}")


def test_learned_success_prior_trains_reports_rates_and_loads(tmp_path):
    from flax import serialization

    from priors import learned_success as ls
    rng = np.random.default_rng(0)
    states = rng.uniform(-1, 1, (4096, 39)).astype(np.float32)
    task_ids = rng.integers(0, 8, 4096).astype(np.int32)
    # success iff the first coordinate, signed by the task's parity, is past a threshold
    labels = ((states[:, 0] * (1 - 2 * (task_ids % 2))) > 0.2).astype(np.float32)
    params, _ = ls.fit_classifier(states[:3072], task_ids[:3072], labels[:3072], epochs=50)
    rates = ls.error_rates(params, states[3072:], task_ids[3072:], labels[3072:])
    assert rates["false_positive"] < 0.1 and rates["false_negative"] < 0.15, rates
    blind = ls.error_rates(jax.tree.map(jnp.zeros_like, params), states, task_ids, labels)
    assert blind["false_negative"] == 1.0  # a zero net says "fail" everywhere: the rates see it
    path = tmp_path / "s.msgpack"
    path.write_bytes(serialization.to_bytes(params))
    prior = priors.make_success(f"learned:{path}")
    inp = priors.PriorInput(state=jnp.asarray(states), task_id=jnp.asarray(task_ids),
                            env_success=jnp.zeros(4096))
    out = np.asarray(jax.jit(priors.success)(prior, inp, jax.random.key(0)))
    assert set(np.unique(out)) <= {0.0, 1.0} and abs(out.mean() - labels.mean()) < 0.05
    with pytest.raises(ValueError, match="no weights"):
        priors.make_success(f"learned:{tmp_path / 'missing.msgpack'}")


def test_shipped_learned_priors_cover_every_task():
    """The shipped weights were trained on the paper's eight tasks (the MT10 additions say so
    through priors.available: tests/test_mt10.py) and the learned success prior says "not
    yet" at each task's reset state."""
    import json
    import os

    from conftest import compiled
    from fac_jax.sweep.grids import LEARNED_SUCCESS
    shipped = os.path.dirname(LEARNED_SUCCESS)
    success_info = json.load(open(os.path.join(shipped, "success.json")))
    assert set(success_info["tasks"]) == set(mjx_envs.PAPER_TASKS)
    for task, rates in success_info["held_out_per_task"].items():
        assert rates["false_positive"] < 0.02 and rates["false_negative"] < 0.1, (task, rates)
    assert set(json.load(open(os.path.join(shipped, "distilled.json")))["tasks"]) == set(
        mjx_envs.PAPER_TASKS)
    success = priors.make_success(f"learned:{os.path.join(shipped, 'success.msgpack')}")
    policy = priors.make_policy(f"distilled:{os.path.join(shipped, 'distilled.msgpack')}")
    for task in mjx_envs.PAPER_TASKS:
        _, reset, _ = compiled(task)
        inp = priors.prior_input(reset(jax.random.key(0)).obs[None], task)
        assert float(priors.success(success, inp, jax.random.key(0))[0]) == 0.0, task
        action, _ = priors.act(policy, inp, (), jax.random.key(0))
        assert action.shape == (1, 4) and bool(jnp.all(jnp.abs(action) <= 1.0)), task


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


def test_host_callable_priors_jit_and_vmap():
    calls = []

    def numpy_policy(state, task_id):  # a "foreign" model: plain NumPy
        calls.append(state.shape)
        return np.tanh(state[..., :4]) * (task_id[..., None] + 1)

    pol = priors.from_callable(numpy_policy, "policy")
    inp = _inp("drawer-open", n=6)
    a, _ = jax.jit(priors.act)(pol, inp, (), jax.random.key(0))
    tid = mjx_envs.task_id("drawer-open")
    np.testing.assert_allclose(np.asarray(a), np.clip(np.tanh(np.asarray(inp.state)[:, :4])
                                                      * (tid + 1), -1, 1), rtol=1e-6)
    # vmapped over an extra axis, the callable sees the batch in one call
    stacked = jax.tree.map(lambda x: jnp.stack([x, x]), inp)
    av, _ = jax.vmap(lambda i: priors.act(pol, i, (), jax.random.key(0)))(stacked)
    assert av.shape == (2, 6, 4) and calls[-1][:2] == (2, 6)
    val = priors.from_callable(lambda s, t: -np.linalg.norm(s[..., :3], axis=-1), "value")
    assert priors.value(val, inp).shape == (6,)
    det = priors.from_callable(lambda s, t: (s[..., 0] > 0).astype(np.float32), "success")
    np.testing.assert_array_equal(np.asarray(priors.success(det, inp, jax.random.key(0))),
                                  (np.asarray(inp.state)[:, 0] > 0).astype(np.float32))
    with pytest.raises(ValueError, match="kind must be"):
        priors.from_callable(numpy_policy, "reward")


def test_a_new_prior_in_a_few_lines():
    """docs/design.md's 'add a prior' example: a value prior by name."""
    import jax.numpy as jnp

    def reach_value():
        return priors.ValuePrior(params=jnp.float32(5.0), name="reach",
                                 value_fn=lambda scale, inp: -scale * jnp.linalg.norm(
                                     inp.state[..., 0:3] - inp.state[..., 4:7], axis=-1))

    priors.register_value("reach", reach_value)
    v = priors.make_value("reach")
    s = np.zeros((2, 39), np.float32)
    s[1, 0:3] = 0.1
    np.testing.assert_allclose(np.asarray(jax.jit(priors.value)(v, priors.prior_input(
        s, "drawer-open"))), [0.0, -5 * np.sqrt(0.03)], rtol=1e-6)
    priors.register_policy("still", lambda: priors.PolicyPrior(
        params=(), act_fn=lambda p, inp, c, k: (jnp.zeros(inp.batch_shape + (4,)), c)))
    assert priors.make_policy("still+invert(0.5)").name.endswith("invert(0.5)")


def test_shipped_weights_go_by_name():
    import os

    import jax

    from priors import make_policy, make_success, make_value, weights_path

    by_name = make_policy("distilled", "drawer-close")
    by_path = make_policy("distilled:" + weights_path("distilled.msgpack"), "drawer-close")
    for a, b in zip(jax.tree.leaves(by_name.params), jax.tree.leaves(by_path.params)):
        assert (a == b).all()
    assert make_success("learned", "drawer-close").name == make_success(
        "learned:" + weights_path("success.msgpack"), "drawer-close").name
    vip = make_value("vip-state", "door-open")
    assert vip.reads == "state"
    same = make_value("vip:" + weights_path("vip-state.msgpack"), "door-open")
    for a, b in zip(jax.tree.leaves(vip.params), jax.tree.leaves(same.params)):
        assert (a == b).all()
    with pytest.raises(ValueError, match="no goal for reach"):
        make_value("vip-state", "reach")
    door = make_value("vip:" + weights_path("vip-state-door-open.msgpack"), "door-open")
    assert door.reads == "state"  # experiments/grids/prior_ablation_vip.py's, door-open only
    with pytest.raises(ValueError, match="no goal for drawer-close"):
        make_value("vip:" + weights_path("vip-state-door-open.msgpack"), "drawer-close")
    pix = make_value("vip", "drawer-close")  # the shipped pixel VIP: the paper's 8 tasks
    assert pix.reads == "pixels"
    with pytest.raises(ValueError, match="no goal for reach"):
        make_value("vip", "reach")


def test_a_missing_shipped_weights_file_names_its_training_command(tmp_path, monkeypatch):
    import priors

    monkeypatch.setattr(priors, "WEIGHTS", str(tmp_path))  # a checkout without the weights
    with pytest.raises(ValueError, match="no shipped 'vip' weights.*priors.vip --obs-type "
                       "pixels --out PATH. and pass vip:PATH"):
        priors.make_value("vip", "drawer-close")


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
