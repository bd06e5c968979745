#!/usr/bin/env bash
# GPU env-throughput grid: `bash experiments/gpu/env_bench.sh RESULTS_DIR [IMPL:OBS ...]`
# (default: warp:state warp:pixels jax:state). Writes one JSON line per (impl, obs, num_envs)
# to RESULTS_DIR/env-bench.jsonl, stderr to RESULTS_DIR/env-bench.log, and the card to
# RESULTS_DIR/nvidia-smi.txt; a failed size is logged and skipped. Environment: SIZES (default
# "1024 4096 16384"), TASK (drawer-open), STEPS (50).
set -u
dir=${1:?usage: env_bench.sh RESULTS_DIR [impl:obs ...]}; shift
mkdir -p "$dir"
jsonl="$dir/env-bench.jsonl"
nvidia-smi > "$dir/nvidia-smi.txt" 2>&1 || true
combos=${*:-"warp:state warp:pixels jax:state"}
sizes=${SIZES:-"1024 4096 16384"}
for c in $combos; do
  impl=${c%%:*}; obs=${c##*:}
  for n in $sizes; do
    python -m fac_jax.cli bench env --task "${TASK:-drawer-open}" --impl "$impl" --obs-type "$obs" \
      --num-envs "$n" --steps "${STEPS:-50}" 2>>"$dir/env-bench.log" | tee -a "$jsonl" \
      || echo "{\"impl\": \"$impl\", \"obs\": \"$obs\", \"num_envs\": $n, \"error\": true}" | tee -a "$jsonl"
  done
done
