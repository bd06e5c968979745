#!/usr/bin/env bash
# GPU env-throughput grid for README: `bash experiments/gpu/env_bench.sh OUTFILE [IMPL OBS]...`
# Appends one JSON line per (impl, obs, num_envs) to OUTFILE; a failed size is logged and skipped.
set -u
out=${1:?usage: env_bench.sh OUTFILE [impl:obs ...]}; shift
combos=${*:-"warp:state warp:pixels jax:state"}
sizes=${SIZES:-"1024 4096 16384"}
for c in $combos; do
  impl=${c%%:*}; obs=${c##*:}
  for n in $sizes; do
    python -m fac_jax.cli bench env --task "${TASK:-drawer-open}" --impl "$impl" --obs "$obs" \
      --num-envs "$n" --steps "${STEPS:-50}" 2>>"$out.log" | tee -a "$out" \
      || echo "{\"impl\": \"$impl\", \"obs\": \"$obs\", \"num_envs\": $n, \"error\": true}" | tee -a "$out"
  done
done
