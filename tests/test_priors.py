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
    shipped = os.path.dirname(priors.weights_path("success.msgpack"))
    success_info = json.load(open(os.path.join(shipped, "success.json")))
    assert set(success_info["tasks"]) == set(mjx_envs.PAPER_TASKS)
    for task, rates in success_info["held_out_per_task"].items():
        assert rates["false_positive"] < 0.02 and rates["false_negative"] < 0.1, (task, rates)
    assert set(json.load(open(os.path.join(shipped, "distilled.json")))["tasks"]) == set(
        mjx_envs.PAPER_TASKS)
    # the replay-trained one: the paper's error rates or better on the held-out envs' replay
    replay_info = json.load(open(os.path.join(shipped, "success-replay.json")))
    assert set(replay_info["tasks"]) == set(mjx_envs.PAPER_TASKS)
    assert replay_info["train"]["samples"] == 50_000  # the paper's 50k
    held = replay_info["held_out"]
    assert held["false_positive"] < 0.017 and held["false_negative"] < 0.099, held
    success = priors.make_success(f"learned:{os.path.join(shipped, 'success.msgpack')}")
    replay = priors.make_success("learned-replay", "drawer-open")
    policy = priors.make_policy(f"distilled:{os.path.join(shipped, 'distilled.msgpack')}")
    for task in mjx_envs.PAPER_TASKS:
        _, reset, _ = compiled(task)
        inp = priors.prior_input(reset(jax.random.key(0)).obs[None], task)
        assert float(priors.success(success, inp, jax.random.key(0))[0]) == 0.0, task
        assert float(priors.success(replay, inp, jax.random.key(0))[0]) == 0.0, task
        action, _ = priors.act(policy, inp, (), jax.random.key(0))
        assert action.shape == (1, 4) and bool(jnp.all(jnp.abs(action) <= 1.0)), task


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
    door = make_value("vip-state-door-open", "door-open")
    assert door.reads == "state"  # experiments/grids/prior_ablation_vip.py's, door-open only
    by_path = make_value("vip:" + weights_path("vip-state-door-open.msgpack"), "door-open")
    for a, b in zip(jax.tree.leaves(door.params), jax.tree.leaves(by_path.params)):
        assert (a == b).all()
    with pytest.raises(ValueError, match="no goal for drawer-close"):
        make_value("vip-state-door-open", "drawer-close")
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
