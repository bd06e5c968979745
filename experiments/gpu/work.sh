#!/usr/bin/env bash
# One device call's measurements, run from copies of the code on the device:
#   /root/snap      `git archive` of the commit being measured (carried as .gpu-snap)
#   /root/snap-old  the commit before a speed change, for side-by-side ratios (.gpu-snap-old)
# Copied to /root/work.sh by the first call of a lease (experiments/results/gpu/*-NOTES.md
# say which calls). JSON lines go to $OUT/bench-train.jsonl, step times to $OUT/log.txt.
#   work.sh SECONDS STEP...   steps run in order; one that would pass SECONDS is skipped
#   work.sh SECONDS sweep GRID TASK [fac sweep args]   resumable sweep, results to $OUT/GRID.tgz
set -u -o pipefail
out=${OUT:?}; total=${1:?}; shift
export PYTHONUNBUFFERED=1
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
end=$(( $(date +%s) + total ))
step() {  # step MAX NAME DIR CLI-ARGS...
  local t=$1 name=$2 dir=$3; shift 3
  local l=$(( end - $(date +%s) )); (( l < t )) && t=$l
  if (( t < 40 )); then echo "== $name skipped ($t s left)" | tee -a "$out/log.txt"; return; fi
  echo "== $name start $(date +%T) timeout $t: ($dir) fac $*" | tee -a "$out/log.txt"
  local t0=$(date +%s)
  (cd "$dir" && PYTHONPATH=$dir timeout "$t" python -m fac_jax.cli "$@") \
    2> >(tee -a "$out/stderr.txt" | grep -E "Error|error|Traceback" >&2) \
    | grep --line-buffered '^{' | sed -u "s/^{/{\"step\": \"$name\", /" \
    | tee -a "$out/bench-train.jsonl"
  echo "== $name end rc=${PIPESTATUS[0]} $(( $(date +%s) - t0 )) s" | tee -a "$out/log.txt"
}
new=/root/snap old=/root/snap-old
px="bench train --task drawer-close --obs pixels"
bf="--set agent.encoder_dtype=bfloat16"
if [[ ${1:-} == sweep ]]; then  # sweep GRID TASK [ARGS...]: stops itself before SECONDS
  grid=$2 task=$3; shift 3
  dir=/root/sweeps/$grid
  (cd $new && PYTHONPATH=$new python -m fac_jax.cli sweep "$grid" --tasks "$task" --out "$dir" \
     --time-limit $(( total - 30 )) --checkpoint-every 100000 "$@") 2>>"$out/stderr.txt" \
    | grep '^{' | tee -a "$out/sweep.jsonl"
  echo "sweep rc=${PIPESTATUS[0]}" | tee -a "$out/log.txt"
  tar -C "$dir" --exclude=programs -czf "$out/$grid.tgz" . ; ls -la "$out"; df -h /root | tail -1
  exit 0
fi
for s in "$@"; do case $s in
  check) python -c 'import mujoco, warp, jax; print("mujoco", mujoco.__version__, "warp", warp.__version__, "jax", jax.__version__, jax.devices())' 2>&1 | tail -1 | tee -a "$out/log.txt" ;;
  old1) step 180 old1 $old $px --runs 1 --iterations 100 ;;   # first: pays Warp's kernel build
  pix1) step 120 pix1 $new $px --runs 1 --iterations 100 ;;
  pix1bf) step 120 pix1bf $new $px --runs 1 --iterations 100 $bf ;;
  pixR) step 200 pixR $new $px --runs 16 --iterations 30 ;;
  oldR) step 150 oldR $old $px --runs 16 --iterations 30 ;;
  pixRbf) step 150 pixRbf $new $px --runs 16 --iterations 30 $bf ;;
  prof) step 200 prof $new $px --runs --iterations 20 --profile /tmp/fac-trace ;;
  profbf) step 200 profbf $new $px --runs --iterations 20 --profile /tmp/fac-trace-bf $bf ;;
  state) step 200 state $new bench train --task drawer-close --obs state --runs 1 64 --iterations 100 ;;
esac; done
ls -la "$out"
exit 0
