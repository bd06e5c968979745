"""Meta-World's MT10 tasks beyond the paper's eight: each reward term against
Meta-World's own `compute_reward` on the same numbers, the JAX experts against Meta-World's
scripted policies, scripted success with action noise, MT10 names and prior coverage."""

import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import mjx_envs
import priors
from fac_jax.demo import scripted_policy, scripted_success_rate
from tests.conftest import compiled

MT10_EXTRA = list(mjx_envs.MT10_EXTRA)


# where compute_reward returns the in_place term the info reports (default: last)
IN_PLACE = {"peg-insert-side": 5}


@pytest.fixture(params=MT10_EXTRA)
def new_task(request):
    return request.param


def _metaworld_env_class(task):
    from metaworld.env_dict import ALL_V3_ENVIRONMENTS
    return ALL_V3_ENVIRONMENTS[task + "-v3"]


def _fake_self(task, env, state):
    """An object with the attributes Meta-World's compute_reward reads, holding our numbers
    (our Franka's fingertip centre as tcp_center, its finger bodies as the pads)."""
    from metaworld.sawyer_xyz_env import SawyerXYZEnv
    cls, t, data = _metaworld_env_class(task), state.info["task"], state.data
    # Meta-World's leftpad is the +y finger: PuckTask.pads says which of ours that is
    left, right = (np.asarray(p, np.float64) for p in getattr(env, "pads", env.finger_pos)(data))
    pads = {"leftpad": left, "rightpad": right}
    m = env.mj_model
    f = types.SimpleNamespace(
        TARGET_RADIUS=cls.TARGET_RADIUS, reward_function_version="v2",
        tcp_center=np.asarray(env.tcp_center(data), np.float64),
        init_tcp=np.asarray(env.init_tcp, np.float64),
        _target_pos=np.asarray(t["target_pos"], np.float64),
        obj_init_pos=np.asarray(t["obj_init_pos"], np.float64),
        hand_init_pos=np.asarray(env.spec.hand_init, np.float64),
        get_body_com=lambda name: pads[name],
        _get_pos_objects=lambda: np.asarray(state.obs[4:7], np.float64),
        _get_site_pos=lambda name: np.asarray(data.site_xpos[m.site(name).id], np.float64))
    if task == "peg-insert-side":  # its in-place margin's start (a constant: see the task)
        from mjx_envs.tasks.peg_insert_side import PEG_HEAD_INIT
        f.peg_head_pos_init = PEG_HEAD_INIT.astype(np.float64)
    for k in ("init_left_pad", "init_right_pad"):  # pick-place's caging margins
        if hasattr(env, k):
            setattr(f, k, np.asarray(getattr(env, k), np.float64))
    for k, v in t.items():  # task-specific reset numbers under Meta-World's names
        if k in ("handle_init",):
            f.window_handle_pos_init = np.asarray(v, np.float64)
        if k in ("init_left_pad", "init_right_pad"):
            setattr(f, k, np.asarray(v, np.float64))
    caging = getattr(cls, "_gripper_caging_reward", SawyerXYZEnv._gripper_caging_reward)
    f._gripper_caging_reward = types.MethodType(caging, f)
    return cls, f


def test_reward_terms_match_metaworld_on_the_same_numbers(new_task):
    """Along a scripted episode (approach, contact, task done): our reward and each term
    returned with it equal Meta-World's compute_reward fed our state."""
    env, reset, step = compiled(new_task)
    policy = scripted_policy(new_task)
    s, checked = reset(jax.random.key(3)), 0
    for t in range(env.horizon):
        a = np.clip(policy.get_action(np.asarray(s.obs, np.float64)), -1, 1)
        s = step(s, jnp.asarray(a, jnp.float32))
        if t % 7 and not float(s.metrics["success"]):
            continue
        cls, fake = _fake_self(new_task, env, s)
        theirs = cls.compute_reward(fake, a.astype(np.float64), np.asarray(s.obs, np.float64))
        m = s.metrics
        np.testing.assert_allclose(float(s.reward), theirs[0], rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(float(m["in_place_reward"]), theirs[IN_PLACE.get(new_task, -1)],
                                   rtol=1e-4, atol=1e-5)
        if new_task == "peg-insert-side":  # it also returns the distance and the grasp term
            np.testing.assert_allclose(float(m["obj_to_target"]), theirs[3], rtol=1e-4,
                                       atol=1e-5)
            np.testing.assert_allclose(float(m["grasp_reward"]), theirs[4], rtol=1e-4,
                                       atol=1e-5)
        checked += 1
        if float(s.metrics["success"]):
            break
    assert checked >= 3 and float(s.metrics["success"]) == 1.0


@pytest.mark.parametrize("seed", [0, 1])
def test_expert_matches_metaworld_policy(new_task, seed):
    """Random states with the hand near the object, so each branch of the policy is hit."""
    rng = np.random.default_rng(seed)
    env, reset, _ = compiled(new_task)
    s0 = np.asarray(reset(jax.random.key(seed)).obs)
    n = 400
    state = np.repeat(s0[None], n, 0).astype(np.float32)
    obj = s0[4:7] + rng.normal(0.0, 0.03, (n, 3))
    state[:, 4:7] = obj
    state[:, :3] = obj + rng.normal(0.0, [0.04, 0.04, 0.1], (n, 3))
    state[:, 3] = rng.uniform(0.0, 1.0, n)
    inp = priors.prior_input(state, new_task)
    ours, _ = jax.jit(priors.act)(priors.make_policy("expert", new_task), inp, (),
                                  jax.random.key(0))
    ref = scripted_policy(new_task)
    theirs = np.stack([np.clip(ref.get_action(x.astype(np.float64)), -1, 1) for x in state])
    np.testing.assert_allclose(np.asarray(ours), theirs, atol=1e-4)


def test_scripted_policy_succeeds_with_action_noise(new_task):
    # N(0, 0.1) on every action, as Meta-World's noisy policy tests (50 resets:
    # experiments/scripted_rates.py, >= 0.9 required); 10 here (pick-place's 50-reset noisy
    # rate is 0.92-0.98, so 6 resets with 5 / 6 needed failed on 2 / 6 now and then)
    assert scripted_success_rate(new_task, episodes=10, seed=2, noise=0.1)["rate"] >= 0.9


def test_mt10_names_and_task_sets():
    assert len(mjx_envs.MT10) == 10 and set(mjx_envs.PAPER_TASKS) <= set(mjx_envs.TASK_IDS)
    assert mjx_envs.TASK_IDS[:8] == mjx_envs.PAPER_TASKS  # old 8-way embeddings stay valid
    assert set(mjx_envs.MT10) <= set(mjx_envs.TASK_IDS)
    ported = [t for t in mjx_envs.MT10 if t in mjx_envs.TASKS]
    assert mjx_envs.expand_tasks(ported + ["drawer-open"]) == tuple(ported)
    if len(ported) == 10:
        assert mjx_envs.expand_tasks(["mt10"]) == mjx_envs.MT10
    else:
        with pytest.raises(ValueError, match="not ported yet"):
            mjx_envs.expand_tasks(["mt10"])


def test_sweep_tasks_mt10_expands_to_the_ten():
    """`fac sweep GRID --tasks mt10`: the grid expansion expands the set name (sweep.programs.expand),
    one run per task, variant and seed, every config validated; the CLI passes --tasks as is."""
    if not set(mjx_envs.MT10) <= set(mjx_envs.TASKS):
        pytest.skip("not all MT10 tasks ported")
    from fac_jax import cli
    from fac_jax.sweep import BUILTIN, Grid, Variant, expand
    grid = Grid("g", (Variant("FAC"), Variant("DrQ-v2", method="drqv2")))
    runs = expand(grid, tasks=["mt10"], seeds=1)
    tasks = list(dict.fromkeys(r.task for r in runs))
    assert tuple(tasks) == mjx_envs.MT10
    assert len(runs) == 10 * len(grid.variants)
    # the paper-like built-in grids value states with the state VIP, trained on the paper's
    # eight: refused by name on the other MT10 tasks, before any compile
    for name in ("main", "prior-ablation", "policy-noise"):
        with pytest.raises(ValueError, match="on reach, .*vip-state.*no goal for"):
            expand(BUILTIN[name], tasks=["mt10"], seeds=1)
    args = cli.build_parser().parse_args(["sweep", "main", "--tasks", "mt10"])
    assert args.tasks == ["mt10"]


def test_missing_learned_priors_fail_before_compile(new_task):
    """The shipped learned priors cover the paper's eight: asking for them on a new task is
    refused by name, when the config is resolved (before any env or compile)."""
    from fac_jax.config import TrainConfig, replace_path, resolve
    from fac_jax.sweep.grids import LEARNED_SUCCESS
    have = priors.available(new_task)
    assert have["expert"] and not have["distilled"] and not have["learned_success"]
    assert have["weak"] and not have["vip_state"]  # weak is calibrated on every MT10 task
    assert priors.available("drawer-open")["learned_success"]
    cfg = replace_path(TrainConfig(), "task", new_task)
    with pytest.raises(ValueError, match="not trained on"):
        resolve(replace_path(cfg, "prior.success", LEARNED_SUCCESS))
    distilled = priors.weights_path("distilled.msgpack")
    with pytest.raises(ValueError, match="not trained on"):
        resolve(replace_path(cfg, "prior.policy", f"distilled:{distilled}"))


def test_squeezed_peg_keeps_the_pads_apart():
    """peg-insert-side's pad contacts (SawyerGripTask.pad_contact): with the scene's, the pads
    squeezing the 0.1 kg peg sank through it and met; now the fingertip gap stays the peg's
    3 cm while it is carried."""
    if "peg-insert-side" not in mjx_envs.TASKS:
        pytest.skip("peg-insert-side not ported")
    env, reset, step = compiled("peg-insert-side")
    policy = scripted_policy("peg-insert-side")
    s, gaps = reset(jax.random.key(4)), []
    for _ in range(80):
        s = step(s, jnp.asarray(policy.get_action(np.asarray(s.obs, np.float64)), jnp.float32))
        if float(s.obs[6]) > 0.06:  # lifted
            gaps.append(float(s.obs[3]) * 2 * 0.04)
    assert len(gaps) > 10 and min(gaps) > 0.027 and max(gaps) < 0.033, gaps
