#!/usr/bin/env bash
# Does one process survive many compiled pixel programs on a GPU? (~6 minutes)
#
#   bash experiments/gpu/many_programs.sh RESULTS_DIR
#
# Runs `fac sweep experiments/grids/many_programs.py` (five small pixel programs, 2000 frames
# each) in ONE process per mode, each mode in its own process under its own timeout, so that a
# crash in one cannot stop the other:
#   fix     FAC_GPU_CAPTURE_FIX=1: fac_jax.gpu_capture's settings (XLA command buffers off,
#           Warp graph mode NONE)
#   nofix   FAC_GPU_CAPTURE_FIX=0: XLA's and MJX's defaults (a pixel sweep once died at its
#           fourth program's compile with them: "CUDA graph capture failed. Warp error:
#           unknown capture stream", CUDA_ERROR_STREAM_CAPTURE_UNSUPPORTED)
# Results in RESULTS_DIR: many_programs.jsonl (the sweep's JSON lines, each with "mode", then one
# line per mode: "rc", "runs_done" of 5, "capture_errors" (stderr lines naming graph capture)),
# rc-MODE (the exit code), stderr-MODE.txt, sweeps/MODE/ (the sweep folders), log.txt.
# The fix works when nofix fails (rc != 0, capture errors, runs_done < 5) and fix ends rc 0 with
# runs_done 5; both passing means the crash did not reproduce at this size.
# Environment: MODES (default "fix nofix"), MODE_SECONDS (timeout per mode, default 170),
# WARP_CACHE (an archive of ~/.cache/warp from bench.sh's warmup, restored first: a fresh
# machine's first Warp program otherwise builds Warp's kernels, 1-3 min).
set -u -o pipefail
results=${1:?usage: many_programs.sh RESULTS_DIR}
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$results"; results=$(cd "$results" && pwd)
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
unset JAX_COMPILATION_CACHE_DIR  # every mode compiles (and autotunes) its programs itself
grid=experiments/grids/many_programs.py
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)
nvidia-smi > "$results/nvidia-smi.txt" 2>&1
if [[ -n ${WARP_CACHE:-} && -f $WARP_CACHE ]]; then
  mkdir -p ~/.cache/warp && tar -C ~/.cache/warp -xzf "$WARP_CACHE" && echo "warp cache restored"
fi

run_mode() {  # run_mode MODE [NAME=VALUE...]: the grid in one process, MODE's environment
  local mode=$1; shift
  local sweep_dir=$results/sweeps/$mode t0; t0=$(date +%s)
  rm -rf "$sweep_dir"
  echo "== $mode start $(date -u +%T) timeout ${MODE_SECONDS:-170} s: $*" | tee -a "$results/log.txt"
  (cd "$here" && env "$@" timeout "${MODE_SECONDS:-170}" python -m fac_jax.cli sweep "$grid" \
     --out "$sweep_dir") 2>"$results/stderr-$mode.txt" | grep --line-buffered '^{' \
    | sed -u "s/^{/{\"mode\": \"$mode\", /" | tee -a "$results/many_programs.jsonl"
  local rc=${PIPESTATUS[0]}
  echo "$rc" > "$results/rc-$mode"
  local done errors
  done=$(find "$sweep_dir/runs" -name status.json 2>/dev/null | wc -l)
  errors=$(grep -c -i -E "graph capture|stream_capture|capture stream" "$results/stderr-$mode.txt")
  echo "{\"mode\": \"$mode\", \"rc\": $rc, \"runs_done\": $done, \"runs\": 5," \
       "\"capture_errors\": $errors, \"wall_s\": $(( $(date +%s) - t0 ))," \
       "\"commit\": \"$commit\", \"date\": \"$(date -u +%F)\"}" | tee -a "$results/many_programs.jsonl"
  echo "== $mode end rc=$rc runs_done=$done capture_errors=$errors" | tee -a "$results/log.txt"
}

for m in ${MODES:-fix nofix}; do case $m in
  fix)   run_mode fix FAC_GPU_CAPTURE_FIX=1 ;;
  nofix) run_mode nofix FAC_GPU_CAPTURE_FIX=0 ;;
  *) echo "unknown mode $m (known: fix nofix)" >&2; exit 2 ;;
esac; done
