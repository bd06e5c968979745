"""experiments/gpu/paper.sh: the queue of the paper's sweeps, checked without a GPU."""

import os
import shlex
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "experiments", "gpu", "paper.sh")


def _dry(out, *entries):
    return subprocess.run(["bash", SCRIPT, str(out), *entries], capture_output=True, text=True,
                          env=os.environ | {"DRY_RUN": "1"})


def test_paper_queue_lists_its_sweeps_in_order_skips_finished_and_refuses_unknown(tmp_path):
    for path in (SCRIPT, os.path.join(ROOT, "experiments", "gpu", "sweep.sh")):
        assert subprocess.run(["bash", "-n", path]).returncode == 0
    r = _dry(tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    names = [x.split(":")[0] for x in lines]
    assert names[:5] == ["state-main", "state-prior-ablation", "state-policy-noise",
                         "state-success-noise", "state-success-only"]
    assert names[-1] == "pixels-main" and len(names) == 11
    assert all("bin-picking" not in x for x in lines[:5])
    assert all("--tasks bin-picking --frames 1000000" in x for x in lines[5:10])
    os.makedirs(tmp_path / "state-main")
    (tmp_path / "state-main" / "complete").touch()
    assert _dry(tmp_path).stdout.splitlines() == lines[1:]
    bad = _dry(tmp_path, "state-main", "nope")
    assert bad.returncode == 2 and "unknown entry nope" in bad.stderr


def test_every_state_sweep_of_the_paper_queue_expands_to_valid_configs(tmp_path):
    """Each queued state sweep's grid, tasks and frames give valid configs (the priors load)
    before any GPU time is spent on them."""
    from fac_jax.sweep import BUILTIN, expand

    for line in _dry(tmp_path).stdout.splitlines():
        name, cmd = line.split(": ", 1)
        if not name.startswith("state-"):
            continue
        args = shlex.split(cmd)[2:]  # fac sweep GRID ...
        grid, rest = args[0], args[1:]
        tasks = rest[rest.index("--tasks") + 1:]
        frames = None
        if "--frames" in tasks:
            frames = int(tasks[tasks.index("--frames") + 1])
            tasks = tasks[:tasks.index("--frames")]
        runs = expand(BUILTIN[grid], tasks=tasks, frames=frames)
        assert {r.task for r in runs} == set(tasks), name
        assert all(r.cfg.frames == (frames or 100_000) for r in runs), name
