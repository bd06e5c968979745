#!/usr/bin/env bash
# A paper grid at the paper's budget on a GPU, in time-boxed pieces that resume:
#
#   bash experiments/gpu/sweep.sh RESULTS_DIR GRID [fac sweep args...]
#
# Runs `fac sweep GRID` into SWEEP_DIR (default RESULTS_DIR/sweeps/NAME, NAME the grid's or its
# file's name without .py) one program per process
# (`--program K`, the paper's methods first; finished programs are skipped): in one process a
# pixel sweep died at its fourth program's compile on an H200 (CUDA graph capture,
# docs/limits.md), and a fresh process ran that program. TIME_LIMIT (seconds, default none)
# bounds the whole loop: each process gets the time left and stops at a checkpoint; running
# the same command again resumes. Each process writes summary.csv, the figure and report.md of
# the runs finished so far (the last one: of all). Each call then archives the sweep folder
# without checkpoints or compiled programs as RESULTS_DIR/GRID.tgz (summary, metrics, report,
# figure) and logs to RESULTS_DIR/sweep-GRID.log (JSON lines: RESULTS_DIR/sweep-GRID.jsonl).
# FROM=A[:B...]: earlier sweep folders (e.g. committed ones under results/) whose finished runs
# of this sweep (the same run and config.json; `fac sweep --copy-runs-from`) are copied into
# SWEEP_DIR first when SWEEP_DIR does not exist yet, so they are skipped and the rest run: a
# grid whose cells were made on different machines, or runs another grid shares (a run in
# several folders: the first one's). Only those runs are copied, never another grid's runs
# or outputs; a FROM holding none of them is said so and not used, so one FROM serves the
# entries it belongs to in a paper.sh call of several.
# PARALLEL=N (default 1): N program processes at once on the same machine, each allowed 0.9/N
# of a GPU's memory (XLA_PYTHON_CLIENT_MEM_FRACTION, taken as needed); once all are done one `--outputs-only` call
# writes the outputs of every finished run (the report's device time counts programs that ran
# side by side once, from the times each run's status.json gives).
# FIT=1 (with TIME_LIMIT): start a program only if it is expected to end in the time left (the
# median wall time of this sweep's finished programs of its method and size, else of the
# largest smaller size of its method, a lower bound, less the share its checkpoint has done; a
# program with no finished one of its method at its size or smaller always starts), else pass
# over it to the next, so a call's last minutes go to programs that finish rather than to
# checkpoints lost when the machine goes back. Programs a checkpoint resumes start first.
# PROGRAMS="K K..." (indices from `fac sweep GRID ... --list-programs`): only these programs, in
# that order (finished ones skipped), for a call that can finish only part of a grid.
#   e.g. TIME_LIMIT=540 bash experiments/gpu/sweep.sh gpu-results prior-ablation --seeds 3
set -u -o pipefail
results=${1:?usage: sweep.sh RESULTS_DIR GRID [fac sweep args...]}; grid=${2:?grid}; shift 2
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$results"; results=$(cd "$results" && pwd)
name=$(basename "$grid" .py)  # a grid file's sweep folder and logs take its name, not its path
dir=${SWEEP_DIR:-$results/sweeps/$name}
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
log=$results/sweep-$name.log
sweep() { (cd "$here" && python -m fac_jax.cli sweep "$grid" --out "$dir" "$@"); }
if [[ -n ${FROM:-} && ! -e $dir ]]; then
  IFS=: read -ra froms <<< "$FROM"
  seeded=$(sweep --copy-runs-from "${froms[@]}" "$@" 2>>"$log" | grep '^{' | tail -1)
  n=$(python -c 'import json, sys; print(json.loads(sys.argv[1])["copied"])' "$seeded" \
      2>/dev/null) || { echo "sweep $name: FROM=$FROM not copied (see $log)" | tee -a "$log"
                        exit 2; }
  if (( n == 0 )); then
    rm -rf "$dir"
    echo "sweep $name: FROM=$FROM holds no finished run of this sweep: not used" | tee -a "$log"
  else
    echo "sweep $name: $n finished runs copied from FROM=$FROM" | tee -a "$log"
  fi
fi
end=$(( $(date +%s) + ${TIME_LIMIT:-0} ))
parallel=${PARALLEL:-1}
[[ $parallel =~ ^[1-9][0-9]*$ ]] || { echo "PARALLEL takes a count >= 1, got $parallel" >&2; exit 2; }
if (( parallel > 1 )); then  # the plan below sees the same memory as each program's process
  export XLA_PYTHON_CLIENT_PREALLOCATE=${XLA_PYTHON_CLIENT_PREALLOCATE:-false}
  export XLA_PYTHON_CLIENT_MEM_FRACTION=${XLA_PYTHON_CLIENT_MEM_FRACTION:-$(python -c \
    "print(round(0.9 / $parallel, 3))")}
fi
plan=$(sweep --list-programs "$@" 2>>"$log" | grep '^{' | tail -1)
# the programs with missing runs: those a checkpoint resumes first (they end soonest), the Brax
# baselines (not in the paper) last, so that a time-boxed call spends its minutes on the paper's
# comparison (K=S: program K and its expected wall time left in seconds, 0 where unknown)
todo=$(python -c 'import json, sys
plan = json.loads(sys.argv[1])["list"]
todo = [p for p in plan if p["missing"]]
todo.sort(key=lambda p: (p["method"].startswith("brax"), not p.get("done")))
if sys.argv[2].split():  # PROGRAMS: these, in the order given
    if not all(k.isdigit() for k in sys.argv[2].split()):
        sys.exit("PROGRAMS takes program indices, got %r" % sys.argv[2])
    pick = [int(k) for k in sys.argv[2].split()]
    bad = sorted(set(pick) - {p["index"] for p in plan})
    if bad:
        sys.exit("PROGRAMS names programs this sweep lacks: %s (it has 0-%d)"
                 % (bad, len(plan) - 1))
    by_index = {p["index"]: p for p in todo}
    todo = [by_index[k] for k in dict.fromkeys(pick) if k in by_index]
print(*("%d=%d" % (p["index"], round(p.get("left_s") or 0)) for p in todo))' "$plan" \
  "${PROGRAMS:-}" 2>&1) || {
  echo "sweep $name: no program list: $todo (see $log) $(date -u +%FT%T)" | tee -a "$log"
  exit 2; }
declare -A expect
for kv in $todo; do expect[${kv%=*}]=${kv#*=}; done
todo=$(for kv in $todo; do printf '%s ' "${kv%=*}"; done); todo=${todo% }
echo "sweep $name: programs to run: ${todo:-none} $(date -u +%FT%T)" | tee -a "$log"
# PARALLEL programs at once, each in its own process (one GPU runs several small programs side by
# side: each alone leaves it idle between its launches); each takes 0.9/PARALLEL of its memory
run_one() {  # program K -> its exit status in $status_dir/K
  local k=$1 left=$2 pick=() limit=(); shift 2
  [[ $k != all ]] && pick=(--program "$k")
  [[ -n ${TIME_LIMIT:-} ]] && limit=(--time-limit "$left")
  sweep "${limit[@]}" --checkpoint-every 60 "${pick[@]}" "$@" 2>>"$log" \
    | grep --line-buffered '^{' | tee -a "$results/sweep-$name.jsonl"
  local r=${PIPESTATUS[0]}
  echo "sweep $name program $k rc=$r $(date -u +%FT%T)" | tee -a "$log"
  echo "$r" > "$status_dir/$k"
}
status_dir=$(mktemp -d)
rc=0 running=0 passed=0
worst() {  # the sweep's exit status from the programs' ones so far: 2 (bad input), 3 (time
  # limit: rerun resumes), else the first crash's (the next program still runs, in a fresh
  # process)
  local f r
  for f in "$status_dir"/*; do
    [[ -f $f ]] || continue; r=$(<"$f")
    if (( r == 2 || r == 3 )); then (( rc == 2 )) || rc=$r
    elif (( r != 0 && rc == 0 )); then rc=$r; fi
  done
}
for k in ${todo:-all}; do  # "all": nothing missing; one call (no compile) writes the outputs
  while (( running >= $parallel )); do wait -n; running=$((running - 1)); done
  worst; (( rc == 2 || rc == 3 )) && break
  left=0
  if [[ -n ${TIME_LIMIT:-} ]]; then
    left=$(( end - $(date +%s) - 30 ))
    if (( left < 60 )); then echo "sweep $name: time limit before program $k" | tee -a "$log"
      rc=3; break; fi
    if [[ -n ${FIT:-} ]] && (( ${expect[$k]:-0} > left )); then
      echo "sweep $name: program $k expected to take ${expect[$k]} s, $left s left: passed over" \
        | tee -a "$log"; passed=1; continue
    fi
  fi
  run_one "$k" "$left" "$@" &
  running=$((running + 1))
done
wait; worst; rm -rf "$status_dir"
(( passed && rc == 0 )) && rc=3  # programs passed over: the same command runs them later
if (( $parallel > 1 )) && [[ -n $todo ]]; then  # the outputs of every finished run, once
  sweep --outputs-only "$@" 2>>"$log" | grep --line-buffered '^{' \
    | tee -a "$results/sweep-$name.jsonl"
fi
echo "sweep $name rc=$rc $(date -u +%FT%T)" | tee -a "$log"
tar -C "$dir" --exclude=programs --exclude=checkpoint.npz -czf "$results/$name.tgz" .
exit "$rc"
