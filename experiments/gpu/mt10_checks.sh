#!/usr/bin/env bash
# The MT10 additions on Warp, for any machine with an NVIDIA GPU:
#
#   bash experiments/gpu/mt10_checks.sh RESULTS_DIR
#
# Each under its own timeout, one JSON line per measurement:
#   RESULTS_DIR/scripted-rates.jsonl  Meta-World's scripted policy (clean, N(0, 0.1) noise) and
#                                     our JAX expert over 50 resets on `warp` (needs `metaworld`)
#   RESULTS_DIR/physics-limits.jsonl  Warp's overflow flags over clean / noisy / random episodes
#   RESULTS_DIR/render.jsonl          pixel frames drawn from Warp's poses against the C engine's
#                                     (results/mt10/render/frames-cpu.npz), and the
#                                     frames themselves (frames-warp.npz / .png)
# Environment: TASKS (default: the five MT10 additions), EPISODES (50).
set -u -o pipefail
dir=${1:?usage: mt10_checks.sh RESULTS_DIR}
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$dir"; dir=$(cd "$dir" && pwd)
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
tasks=${TASKS:-window-open reach push pick-place peg-insert-side}
nvidia-smi > "$dir/nvidia-smi.txt" 2>&1
step() {  # step SECONDS NAME COMMAND...
  local t=$1 name=$2; shift 2
  echo "== $name start $(date -u +%T): $*" | tee -a "$dir/log.txt"
  (cd "$here" && timeout "$t" "$@") > >(grep --line-buffered '^{' | tee "$dir/$name.jsonl") \
    2>> "$dir/stderr.txt"
  echo "== $name end rc=$? $(date -u +%T)" | tee -a "$dir/log.txt"
}
step 150 render python -m experiments.render_check --impl warp --tasks $tasks --out "$dir" \
  --reference results/mt10/render/frames-cpu.npz
step 200 physics-limits python -m experiments.physics_limits --impls warp --tasks $tasks \
  --episodes 16
step 240 scripted-rates python -m experiments.scripted_rates --impl warp --tasks $tasks \
  --episodes "${EPISODES:-50}"
