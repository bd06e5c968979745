"""Sweep variants: those that compile programs of their own (kept apart from test_sweep.py so
the two test workers share the compile-heavy sweeps evenly): the prior alone and BC evaluated,
a pixel sweep, and the batched ablations computing what the presets do; and what the `main`
grid's variants resolve to."""

import glob
import os

import numpy as np
import pytest
from test_sweep import GRID, _by_run, _summary  # the tests folder is on sys.path (no package)

from fac_jax.config import PRESETS
from fac_jax.sweep import BUILTIN, default_sweep_dir, expand, group, load_grid, run_grid
from fac_jax.sweep.programs import _slug


def test_prior_alone_and_bc_variants_are_evaluated_not_trained(tmp_path):
    from fac_jax.sweep import Grid, Variant

    tiny = load_grid(GRID).base
    grid = Grid("methods", (Variant("prior", method="prior"),
                            Variant("bc", method="bc", overrides={
                                "agent.pretrain_demos": 2, "agent.pretrain_rounds": 2,
                                "agent.pretrain_steps": 5})),
                tasks=("drawer-close",), seeds=2, frames=48, base=tiny)
    run_grid(grid, str(tmp_path), progress=False)
    by = _by_run(_summary(str(tmp_path)))
    prior = [by[f"drawer-close--prior--s{s}"][0] for s in (1, 2)]
    assert [r["frames"] for r in prior] == ["0", "0"]
    # the expert alone solves drawer-close (1.00 over 50 resets: docs/results.md)
    assert all(float(r["eval_success_rate"]) >= 0.5 for r in prior), prior
    bc = by["drawer-close--bc--s1"]
    assert len(bc) == 1 and bc[0]["status"] == "done" and bc[0]["critic_loss"] == "nan"


@pytest.mark.slow
def test_a_pixel_sweep_batches_runs_and_resumes(tmp_path):
    """2 seeds x 2 variants of pixel runs: one vmapped program, killed after its first chunk
    and resumed to the end."""
    from fac_jax.sweep import Grid, Variant

    grid = Grid("px", (Variant("fac"), Variant("lam 10", overrides={"agent.lam": 10.0})),
                tasks=("drawer-close",), seeds=2, frames=48,
                base=load_grid(GRID).base | {"obs_type": "pixels"})
    assert [len(p.runs) for p in group(expand(grid), 64)] == [4]
    killed = run_grid(grid, str(tmp_path), progress=False, stop_after_chunks=1)
    assert killed["programs_run"] == 0
    assert len(glob.glob(f"{tmp_path}/programs/*/checkpoint.npz")) == 1
    first = {p: _rows(p)[0] for p in glob.glob(f"{tmp_path}/runs/*/metrics.csv")}
    assert len(first) == 4
    assert run_grid(grid, str(tmp_path), progress=False)["programs_run"] == 1
    by = _by_run(_summary(str(tmp_path)))
    assert len(by) == 4
    for name, rows in by.items():
        assert [r["frames"] for r in rows] == ["24", "48"], name
        assert rows[-1]["status"] == "done" and np.isfinite(float(rows[-1]["critic_loss"]))
    for p, row in first.items():  # the resumed runs kept the rows written before the kill
        np.testing.assert_equal(_rows(p)[0], row, err_msg=p)


def _rows(path):
    """metrics.csv as floats."""
    import csv

    with open(path) as f:
        return [{k: float(v) for k, v in r.items() if k != "wall_time_s"}
                for r in csv.DictReader(f)]


def test_a_run_too_large_for_the_device_is_refused_before_compiling():
    from fac_jax.sweep.execute import make_mesh, runs_that_fit
    from fac_jax import TrainConfig

    with pytest.raises(ValueError, match="lower replay_size"):
        runs_that_fit(TrainConfig(task="drawer-close"), make_mesh(), fraction=1e-6)


@pytest.mark.slow
def test_batched_ablations_compute_what_the_presets_do(tmp_path):
    """The built-in prior-ablation grid writes each ablation as numbers (one program); each
    must train exactly as its structural preset does."""
    from fac_jax.sweep import Grid, Variant
    from fac_jax.sweep.grids import MAIN_PRIOR, MAIN_VALUE

    batched = BUILTIN["prior-ablation"].variants[1:]
    presets = ("no-policy-prior", "no-value-prior", "no-success-prior", "no-success-buffer")
    # each preset on the grid's own priors, less the one it removes
    own = {"no-policy-prior": ({}, MAIN_VALUE), "no-value-prior": (MAIN_PRIOR, {})}
    grid = Grid("equiv", tuple(Variant(p, overrides=own.get(p, (MAIN_PRIOR,))[0] | PRESETS[p],
                                       by_obs=own.get(p, (None, MAIN_VALUE))[1])
                               for p in presets) + batched,
                tasks=("drawer-open",), seeds=1, frames=48, base=load_grid(GRID).base)
    assert len(group(expand(grid), 64)) == len(presets) + 2
    run_grid(grid, str(tmp_path), progress=False)
    by = _by_run(_summary(str(tmp_path)))
    same = ("frames", "eval_success_rate", "eval_return", "critic_loss", "actor_loss", "q",
            "reward")
    for p, v in zip(presets, batched):
        rp = by[f"drawer-open--{p}--s1"]
        rv = by[f"drawer-open--{_slug(v.name)}--s1"]
        assert len(rp) == len(rv) == 2
        np.testing.assert_allclose([[float(r[k]) for k in same] for r in rv],
                                   [[float(r[k]) for k in same] for r in rp],
                                   rtol=1e-3, atol=1e-5, err_msg=p)


def test_a_sweep_folder_is_named_after_its_grid_not_its_path():
    assert default_sweep_dir("main") == os.path.join("sweeps", "main")
    for spec in ("experiments/grids/door_open_swaps.py", "/elsewhere/grids/door_open_swaps.py"):
        assert default_sweep_dir(spec) == os.path.join("sweeps", "door_open_swaps")


def test_main_grids_fac_values_with_vip_on_what_it_sees_and_drqv2_keeps_its_mlps():
    """`main`'s FAC: the calibrated `weak` policy prior, the state VIP on state runs and the pixel
    VIP on pixel runs (Variant.by_obs), --set still replacing it; the DrQ-v2 variants keep
    DrQ-v2's MLPs (no LayerNorm), FAC has LayerNorm by default."""
    from fac_jax.sweep import BUILTIN, expand
    from fac_jax.sweep.grids import Grid, Variant

    runs = {r.variant: r.cfg for r in expand(BUILTIN["main"], tasks=["drawer-open"], seeds=1)}
    fac = runs["FAC"]
    assert (fac.prior.policy, fac.prior.value, fac.prior.success) == ("weak", "vip-state", "ground_truth")
    assert fac.agent.layernorm_mlp
    assert not runs["DrQ-v2"].agent.layernorm_mlp and not runs["DrQ-v2 warm-up"].agent.layernorm_mlp
    assert runs["DrQ-v2"].prior.value == "none"
    grid = Grid("g", (Variant("v", by_obs={"pixels": {"prior.value": "oracle(0)"}}),),
                tasks=("drawer-open",), seeds=1)
    (state,) = expand(grid)
    (pixels,) = expand(grid, extra={"obs_type": "pixels"})
    (given,) = expand(grid, extra={"obs_type": "pixels", "prior.value": "oracle"})
    assert (state.cfg.prior.value, pixels.cfg.prior.value, given.cfg.prior.value) == (
        "oracle", "oracle(0)", "oracle")
