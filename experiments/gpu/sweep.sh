#!/usr/bin/env bash
# A paper grid at the paper's budget on a GPU, in time-boxed pieces that resume:
#
#   bash experiments/gpu/sweep.sh RESULTS_DIR GRID [fac sweep args...]
#
# Runs `fac sweep GRID` into SWEEP_DIR (default RESULTS_DIR/sweeps/GRID), stopping itself after
# TIME_LIMIT seconds (default: none) at a checkpoint; running the same command again resumes
# it. Each call then archives the sweep folder without checkpoints or compiled programs as
# RESULTS_DIR/GRID.tgz (summary, metrics, report, figure) and logs to RESULTS_DIR/sweep-GRID.log.
# FROM: an earlier sweep folder of the same grid and settings (e.g. one under
# experiments/results/), copied into SWEEP_DIR first when SWEEP_DIR does not exist yet, so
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
limit=(); [[ -n ${TIME_LIMIT:-} ]] && limit=(--time-limit $(( TIME_LIMIT - 30 )))
name=$(basename "$grid" .py)
(cd "$here" && python -m fac_jax.cli sweep "$grid" --out "$dir" "${limit[@]}" \
   --checkpoint-every 60 "$@") 2>>"$results/sweep-$name.log" | grep --line-buffered '^{' \
  | tee -a "$results/sweep-$name.jsonl"
rc=${PIPESTATUS[0]}
echo "sweep $name rc=$rc $(date -u +%FT%T)" | tee -a "$results/sweep-$name.log"
tar -C "$dir" --exclude=programs --exclude=checkpoint.npz -czf "$results/$name.tgz" .
exit "$rc"
