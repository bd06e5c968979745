#!/usr/bin/env bash
# A paper grid at the paper's budget on a GPU, in time-boxed pieces that resume:
#
#   bash experiments/gpu/sweep.sh RESULTS_DIR GRID [fac sweep args...]
#
# Runs `fac sweep GRID` into SWEEP_DIR (default RESULTS_DIR/sweeps/GRID) one program per process
# (`--program K`, the paper's methods first; finished programs are skipped): in one process a
# pixel sweep died at its fourth program's compile on an H200 (CUDA graph capture,
# docs/limits.md), and a fresh process ran that program. TIME_LIMIT (seconds, default none)
# bounds the whole loop: each process gets the time left and stops at a checkpoint; running
# the same command again resumes. Each process writes summary.csv, the figure and report.md of
# the runs finished so far (the last one: of all). Each call then archives the sweep folder
# without checkpoints or compiled programs as RESULTS_DIR/GRID.tgz (summary, metrics, report,
# figure) and logs to RESULTS_DIR/sweep-GRID.log (JSON lines: RESULTS_DIR/sweep-GRID.jsonl).
# FROM: an earlier sweep folder of the same grid and settings (e.g. one under
# results/), copied into SWEEP_DIR first when SWEEP_DIR does not exist yet, so
# its finished runs are skipped and the rest run.
#   e.g. TIME_LIMIT=540 bash experiments/gpu/sweep.sh gpu-results prior-ablation --seeds 3
set -u -o pipefail
results=${1:?usage: sweep.sh RESULTS_DIR GRID [fac sweep args...]}; grid=${2:?grid}; shift 2
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$results"; results=$(cd "$results" && pwd)
dir=${SWEEP_DIR:-$results/sweeps/$grid}
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
if [[ -n ${FROM:-} && ! -e $dir ]]; then
  [[ -f $FROM/sweep.json ]] || { echo "FROM=$FROM holds no sweep.json" >&2; exit 2; }
  mkdir -p "$(dirname "$dir")" && cp -r "$FROM" "$dir"
fi
name=$(basename "$grid" .py)
log=$results/sweep-$name.log
end=$(( $(date +%s) + ${TIME_LIMIT:-0} ))
sweep() { (cd "$here" && python -m fac_jax.cli sweep "$grid" --out "$dir" "$@"); }
plan=$(sweep --list-programs "$@" 2>>"$log" | grep '^{' | tail -1)
# the programs with missing runs, the paper's methods first and the Brax baselines (not in the
# paper) last, so that a time-boxed call spends its minutes on the paper's comparison
todo=$(python -c 'import json, sys
todo = [p for p in json.loads(sys.argv[1])["list"] if p["missing"]]
print(*(p["index"] for p in sorted(todo, key=lambda p: p["method"].startswith("brax"))))' "$plan") || {
  echo "sweep $name: no program list (see $log) $(date -u +%FT%T)" | tee -a "$log"; exit 2; }
echo "sweep $name: programs to run: ${todo:-none} $(date -u +%FT%T)" | tee -a "$log"
rc=0
for k in ${todo:-all}; do  # "all": nothing missing; one call (no compile) writes the outputs
  limit=()
  if [[ -n ${TIME_LIMIT:-} ]]; then
    left=$(( end - $(date +%s) - 30 ))
    if (( left < 60 )); then echo "sweep $name: time limit before program $k" | tee -a "$log"
      rc=3; break; fi
    limit=(--time-limit "$left")
  fi
  pick=(); [[ $k != all ]] && pick=(--program "$k")
  sweep "${limit[@]}" --checkpoint-every 60 "${pick[@]}" "$@" 2>>"$log" \
    | grep --line-buffered '^{' | tee -a "$results/sweep-$name.jsonl"
  r=${PIPESTATUS[0]}
  echo "sweep $name program $k rc=$r $(date -u +%FT%T)" | tee -a "$log"
  (( r == 3 || r == 2 )) && { rc=$r; break; }  # time limit (rerun resumes) / bad input
  (( r != 0 && rc == 0 )) && rc=$r  # a crash: the next program still runs, in a fresh process
done
echo "sweep $name rc=$rc $(date -u +%FT%T)" | tee -a "$log"
tar -C "$dir" --exclude=programs --exclude=checkpoint.npz -czf "$results/$name.tgz" .
exit "$rc"
