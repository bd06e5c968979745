#!/usr/bin/env bash
# Does one process survive many compiled programs on a GPU? (~6 minutes)
#
#   bash experiments/gpu/many_programs.sh RESULTS_DIR
#
# TEST=sweep (default): `fac sweep experiments/grids/many_programs.py` (five small pixel
# programs, 2000 frames each) in ONE process per mode. TEST=rates: `python -m
# experiments.prior_rates` of the `weak` prior on the paper's eight tasks, 16 resets each, in
# one process per mode (state rollouts, a program per task; on one H100 the sixth task's Warp
# call once failed this way, ~10 s a task). Each mode runs in its own process under its own
# timeout, so that a crash in one cannot stop the others:
#   nofix   XLA's and MJX's defaults (a pixel sweep once died at its fourth program's compile
#           with them: "CUDA graph capture failed. Warp error: unknown capture stream",
#           CUDA_ERROR_STREAM_CAPTURE_UNSUPPORTED)
#   fix     both captures off (fac_jax.gpu_capture's settings, FAC_GPU_CAPTURE_FIX=1: XLA
#           command buffers off, Warp graph mode NONE; once measured about 2x slower)
#   xla     only XLA's command buffers off (Warp still captures its graphs)
#   warp    only Warp's graph mode NONE (XLA's command buffers on)
# Results in RESULTS_DIR: many_programs.jsonl (the JSON lines, each with "mode", then one line
# per mode: "rc", "done" of "of" (runs or tasks), "capture_errors" (stderr lines naming graph
# capture or an unknown stream), "wall_s"), rc-MODE, stderr-MODE.txt, sweeps/MODE/, log.txt.
# A setting works when nofix fails (rc != 0, capture errors, done < of) and it ends rc 0 with
# all done; all passing means the crash did not reproduce at this size. The fastest such mode
# is the candidate for fac_jax.gpu_capture.
# Environment: TEST, MODES (default "fix nofix"), MODE_SECONDS (timeout per mode, default
# 170), WARP_CACHE (an archive of ~/.cache/warp from bench.sh's warmup, restored first: a fresh
# machine's first Warp program otherwise builds Warp's kernels, 1-3 min).
set -u -o pipefail
results=${1:?usage: many_programs.sh RESULTS_DIR}
test=${TEST:-sweep}
case $test in
  sweep) of=5 ;;
  rates) of=8 ;;
  *) echo "unknown TEST $test (known: sweep rates)" >&2; exit 2 ;;
esac
for m in ${MODES:-fix nofix}; do
  [[ " nofix fix xla warp " == *" $m "* ]] || { echo "unknown mode $m (known: nofix fix xla warp)" >&2
    exit 2; }
done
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

off="--xla_gpu_enable_command_buffer="

run_mode() {  # run_mode MODE [NAME=VALUE...]: the test in one process, MODE's environment
  local mode=$1; shift
  local sweep_dir=$results/sweeps/$mode t0 cmd; t0=$(date +%s)
  rm -rf "$sweep_dir"
  if [[ $test == sweep ]]; then cmd=(python -m fac_jax.cli sweep "$grid" --out "$sweep_dir")
  else cmd=(python -m experiments.prior_rates --tasks drawer-open drawer-close
            button-press-topdown window-close door-open door-unlock bin-picking hammer
            --policies weak --episodes 16 --seed 1 --impl warp); fi
  echo "== $mode $test start $(date -u +%T) timeout ${MODE_SECONDS:-170} s: $*" \
    | tee -a "$results/log.txt"
  # FAC_GPU_CAPTURE_FIX=0: the mode's own settings, not fac sweep's
  (cd "$here" && env FAC_GPU_CAPTURE_FIX=0 "$@" timeout "${MODE_SECONDS:-170}" "${cmd[@]}") \
    2>"$results/stderr-$mode.txt" | grep --line-buffered '^{' \
    | sed -u "s/^{/{\"mode\": \"$mode\", \"test\": \"$test\", /" \
    | tee -a "$results/many_programs.jsonl"
  local rc=${PIPESTATUS[0]}
  echo "$rc" > "$results/rc-$mode"
  local done errors
  if [[ $test == sweep ]]; then done=$(find "$sweep_dir/runs" -name status.json 2>/dev/null | wc -l)
  else done=$(grep -c "\"mode\": \"$mode\", \"test\": \"rates\", \"task\"" \
                "$results/many_programs.jsonl"); fi
  errors=$(grep -c -i -E "graph capture|stream_capture|capture stream|unknown stream" \
    "$results/stderr-$mode.txt")
  echo "{\"mode\": \"$mode\", \"test\": \"$test\", \"rc\": $rc, \"done\": $done," \
       "\"of\": $of, \"capture_errors\": $errors, \"wall_s\": $(( $(date +%s) - t0 ))," \
       "\"commit\": \"$commit\", \"date\": \"$(date -u +%F)\"}" \
    | tee -a "$results/many_programs.jsonl"
  echo "== $mode end rc=$rc done=$done/$of capture_errors=$errors" | tee -a "$results/log.txt"
}

for m in ${MODES:-fix nofix}; do case $m in
  nofix) run_mode nofix ;;
  fix)   run_mode fix XLA_FLAGS="${XLA_FLAGS:-} $off" FAC_WARP_GRAPH_MODE=NONE ;;
  xla)   run_mode xla XLA_FLAGS="${XLA_FLAGS:-} $off" ;;
  warp)  run_mode warp FAC_WARP_GRAPH_MODE=NONE ;;
esac; done
