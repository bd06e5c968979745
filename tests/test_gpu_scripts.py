"""experiments/gpu/paper.sh (the queue of the paper's sweeps) and sweep.sh (its programs, one
process each, PARALLEL at once), checked without a GPU."""

import os
import shlex
import subprocess
import sys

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
    assert names[10:] == ["pixels-main", "pixels-door-open-swaps", "pixels-prior-ablation",
                          "pixels-policy-noise", "pixels-success-noise"]
    assert all("bin-picking" not in x for x in lines[:5])
    assert all("--tasks bin-picking --frames 1000000" in x for x in lines[5:10])
    os.makedirs(tmp_path / "state-main")
    (tmp_path / "state-main" / "complete").touch()
    assert _dry(tmp_path).stdout.splitlines() == lines[1:]
    bad = _dry(tmp_path, "state-main", "nope")
    assert bad.returncode == 2 and "unknown entry nope" in bad.stderr


def test_every_sweep_of_the_paper_queue_expands_to_valid_configs(tmp_path):
    """Each queued sweep's grid, tasks, frames and --set give valid configs (the priors load,
    pixel ones included) before any GPU time is spent on them."""
    from fac_jax.config import parse_sets
    from fac_jax.sweep import expand, load_grid

    for line in _dry(tmp_path).stdout.splitlines():
        name, cmd = line.split(": ", 1)
        args = shlex.split(cmd)[2:]  # fac sweep GRID ...
        grid, rest = load_grid(os.path.join(ROOT, args[0]) if args[0].endswith(".py")
                               else args[0]), args[1:]
        sets = rest[rest.index("--set") + 1:] if "--set" in rest else []
        rest = rest[:rest.index("--set")] if "--set" in rest else rest
        tasks = rest[rest.index("--tasks") + 1:] if "--tasks" in rest else None
        frames = None
        if tasks and "--frames" in tasks:
            frames = int(tasks[tasks.index("--frames") + 1])
            tasks = tasks[:tasks.index("--frames")]
        runs = expand(grid, tasks=tasks, frames=frames, extra=parse_sets(sets))
        assert {r.task for r in runs} == set(tasks or grid.tasks), name
        assert all(r.cfg.frames == (frames or grid.frames) for r in runs), name
        if name.startswith("pixels-") and name != "pixels-door-open-swaps":
            assert {r.cfg.obs_type for r in runs} == {"pixels"}, name


# stands in for `python -m fac_jax.cli sweep` in sweep.sh: lists three programs (the second a
# Brax baseline; expected to take 100 s, unknown and 5.4 s) and a finished fourth
# (FAKE_MISSING_3=1: unfinished, 80% done at a checkpoint, 20 s left); the grid and --out it got in FAKE_LOG.plan; "copies"
# FAKE_COPIED (default 1) runs for --copy-runs-from (FAKE_COPY_RC: fails); logs each
# program's start and end, exits with FAKE_RC_<K> (default 0)
FAKE = r"""#!/usr/bin/env bash
[[ $1 == -m ]] || exec "$REAL_PYTHON" "$@"
args=" $* "
if [[ $args == *" --list-programs "* ]]; then
  echo "$4 $6" >> "$FAKE_LOG.plan"
  echo '{"list": [{"index": 0, "method": "fac", "runs": 1, "missing": 1, "expected_s": 100,
    "done": 0, "left_s": 100},
    {"index": 1, "method": "brax-ppo", "runs": 1, "missing": 1, "expected_s": null, "done": 0,
    "left_s": null},
    {"index": 2, "method": "drqv2", "runs": 1, "missing": 1, "expected_s": 5.4, "done": 0,
    "left_s": 5.4},
    {"index": 3, "method": "fac", "runs": 1, "missing": '"${FAKE_MISSING_3:-0}"',
    "expected_s": 100, "done": 0.8, "left_s": 20}]}' | tr -d '\n'; echo; exit 0
fi
if [[ $args == *" --copy-runs-from "* ]]; then
  [[ -n ${FAKE_COPY_RC:-} ]] && exit "$FAKE_COPY_RC"
  from=${args#* --copy-runs-from }; echo "copy ${from%% --tasks *}" >> "$FAKE_LOG"
  (( ${FAKE_COPIED:-1} )) && mkdir -p "$6/runs"
  echo '{"copied": '"${FAKE_COPIED:-1}"'}'; exit 0
fi
if [[ $args == *" --outputs-only "* ]]; then echo "outputs" >> "$FAKE_LOG"; exit 0; fi
k=${args##* --program }; k=${k%% *}
echo "start $k ${XLA_PYTHON_CLIENT_MEM_FRACTION:-none}" >> "$FAKE_LOG"
sleep "${FAKE_SLEEP:-1}"; echo "end $k" >> "$FAKE_LOG"
rc=FAKE_RC_$k; exit "${!rc:-0}"
"""


def _pool(tmp_path, grid="main", **env):
    bin_ = tmp_path / "bin"
    bin_.mkdir(exist_ok=True)
    (bin_ / "python").write_text(FAKE)
    (bin_ / "python").chmod(0o755)
    log = tmp_path / "fake.log"
    log.write_text("")
    r = subprocess.run(["bash", os.path.join(ROOT, "experiments", "gpu", "sweep.sh"),
                        str(tmp_path / "res"), grid, "--tasks", "drawer-open"],
                       capture_output=True, text=True,
                       env=os.environ | {"PATH": f"{bin_}:{os.environ['PATH']}",
                                         "REAL_PYTHON": sys.executable,
                                         "FAKE_LOG": str(log)} | env)
    return r, log.read_text().splitlines()


def test_sweep_runs_parallel_programs_brax_last_then_the_outputs_once(tmp_path):
    r, log = _pool(tmp_path, PARALLEL="2")
    assert r.returncode == 0, r.stderr
    # 0 and 2 (the paper's methods) start side by side, each with its share of the memory;
    # the Brax program (1) starts when one of them ends
    assert sorted(log[:2]) == ["start 0 0.45", "start 2 0.45"], log
    assert log.index("start 1 0.45") > min(log.index("end 0"), log.index("end 2"))
    assert log[-1] == "outputs" and log.count("outputs") == 1
    assert "programs to run: 0 2 1" in r.stdout


def test_sweep_stops_at_a_time_limit_and_goes_on_after_a_crash(tmp_path):
    r, log = _pool(tmp_path, FAKE_RC_0="3")  # one at a time: program 0 stops at its limit
    assert r.returncode == 3 and log == ["start 0 none", "end 0"], log
    r, log = _pool(tmp_path, FAKE_RC_0="1")  # a crash: the next programs still run
    assert r.returncode == 1 and [x for x in log if x.startswith("start")] == [
        "start 0 none", "start 2 none", "start 1 none"], log
    assert "outputs" not in log  # one process at a time writes its outputs itself
    r, log = _pool(tmp_path, PARALLEL="0")
    assert r.returncode == 2 and "PARALLEL takes a count >= 1" in r.stderr and log == []


def test_sweep_fit_passes_over_a_program_expected_to_outlast_the_time_left(tmp_path):
    # 95 s less the 30 s kept for the outputs: 65 s, too short for program 0's 100 s
    r, log = _pool(tmp_path, TIME_LIMIT="95", FIT="1", FAKE_SLEEP="0.1")
    assert r.returncode == 3, r.stderr  # time limit: the same command runs program 0 later
    assert [x for x in log if x.startswith("start")] == ["start 2 none", "start 1 none"], log
    assert "program 0 expected to take 100 s" in r.stdout
    r, log = _pool(tmp_path, TIME_LIMIT="95", FAKE_SLEEP="0.1")  # without FIT every one starts
    assert r.returncode == 0 and [x for x in log if x.startswith("start")] == [
        "start 0 none", "start 2 none", "start 1 none"], log
    # a program its checkpoint has 80% done goes first, judged by the 20 s it has left
    r, log = _pool(tmp_path, TIME_LIMIT="95", FIT="1", FAKE_SLEEP="0.1", FAKE_MISSING_3="1")
    assert [x for x in log if x.startswith("start")] == [
        "start 3 none", "start 2 none", "start 1 none"], log
    assert "programs to run: 3 0 2 1" in r.stdout


def test_sweep_seeds_from_folders_only_where_they_hold_finished_runs(tmp_path):
    src, other = tmp_path / "from", tmp_path / "other"
    dest = tmp_path / "res" / "sweeps" / "main"
    r, log = _pool(tmp_path, FROM=f"{src}:{other}")  # `fac sweep --copy-runs-from`, in order
    assert r.returncode == 0 and log[0] == f"copy {src} {other}", log
    assert "1 finished runs copied from FROM" in r.stdout and dest.is_dir()
    r, log = _pool(tmp_path, FROM=str(src))  # the sweep folder exists: nothing copied again
    assert r.returncode == 0 and not log[0].startswith("copy"), log
    (tmp_path / "b").mkdir()
    r, log = _pool(tmp_path / "b", FROM=str(src), FAKE_COPIED="0")  # none of its runs is there
    assert "holds no finished run of this sweep: not used" in r.stdout
    assert not (tmp_path / "b" / "res" / "sweeps" / "main").exists() and "start 0 none" in log
    (tmp_path / "c").mkdir()
    r, log = _pool(tmp_path / "c", FROM=str(src), FAKE_COPY_RC="2")  # e.g. a FROM not a sweep
    assert r.returncode == 2 and "not copied" in r.stdout and not any(
        x.startswith("start") for x in log), log


def test_sweep_of_a_grid_file_takes_its_name_wherever_the_file_is(tmp_path):
    grid = os.path.join(ROOT, "experiments", "grids", "stability.py")
    r, log = _pool(tmp_path, grid=grid)
    assert r.returncode == 0, r.stderr
    res = tmp_path / "res"
    assert (tmp_path / "fake.log.plan").read_text().split() == [grid, str(res / "sweeps" /
                                                                          "stability")]
    assert (res / "stability.tgz").is_file() and (res / "sweep-stability.log").is_file()


# stands in for the rates test's `python -m experiments.prior_rates` in many_programs.sh: logs
# the capture settings it got; with both captures on, fails at the sixth task as a GPU once did
FAKE_RATES = r"""#!/usr/bin/env bash
[[ $1 == -m ]] || exec "$REAL_PYTHON" "$@"
echo "${XLA_FLAGS:-none}|${FAC_WARP_GRAPH_MODE:-default}" >> "$FAKE_LOG"
for i in 1 2 3 4 5 6 7 8; do
  if (( i == 6 )) && [[ ${FAC_WARP_GRAPH_MODE:-} != NONE && ${XLA_FLAGS:-} != *command_buffer=* ]]
  then echo "RuntimeError: Warp error: unknown stream" >&2; exit 1; fi
  echo "{\"task\": \"t$i\", \"rate\": 0.1}"
done
"""


def test_many_programs_modes_set_each_capture_and_count_what_finished(tmp_path):
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    (bin_ / "python").write_text(FAKE_RATES)
    (bin_ / "python").chmod(0o755)
    log = tmp_path / "fake.log"
    env = os.environ | {"PATH": f"{bin_}:{os.environ['PATH']}", "REAL_PYTHON": sys.executable,
                        "FAKE_LOG": str(log), "TEST": "rates", "MODES": "nofix fix xla warp"}
    env.pop("XLA_FLAGS", None)
    script = os.path.join(ROOT, "experiments", "gpu", "many_programs.sh")
    r = subprocess.run(["bash", script, str(tmp_path / "res")], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 0, r.stderr
    off = " --xla_gpu_enable_command_buffer="
    assert log.read_text().splitlines() == [
        "none|default", f"{off}|NONE", f"{off}|default", "none|NONE"]
    import json

    ends = {x["mode"]: x for x in map(json.loads,
                                      (tmp_path / "res" / "many_programs.jsonl").read_text()
                                      .splitlines()) if "rc" in x}
    assert (ends["nofix"]["rc"], ends["nofix"]["done"], ends["nofix"]["capture_errors"]) == (
        1, 5, 1)
    for mode in ("fix", "xla", "warp"):
        assert (ends[mode]["rc"], ends[mode]["done"], ends[mode]["of"]) == (0, 8, 8), mode
    bad = subprocess.run(["bash", script, str(tmp_path / "res2")], capture_output=True,
                         text=True, env=env | {"MODES": "nofix nope"})
    assert bad.returncode == 2 and "unknown mode nope" in bad.stderr
    assert not (tmp_path / "res2").exists()


def test_sweep_runs_only_the_programs_named_in_their_order(tmp_path):
    r, log = _pool(tmp_path, PROGRAMS="2 3 0", FAKE_SLEEP="0.1")  # 3 is finished: skipped
    assert r.returncode == 0, r.stderr
    assert [x for x in log if x.startswith("start")] == ["start 2 none", "start 0 none"], log
    assert "programs to run: 2 0" in r.stdout
    for i, (bad, why) in enumerate((("1 7", "lacks: [7] (it has 0-3)"),
                                    ("1,2", "takes program indices"))):
        (tmp_path / str(i)).mkdir()
        r, log = _pool(tmp_path / str(i), PROGRAMS=bad)
        assert r.returncode == 2 and why in r.stdout and log == [], (r.stdout, log)
