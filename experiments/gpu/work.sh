#!/usr/bin/env bash
# Copied to /root/work.sh on the device by the first stash call (experiments/results/gpu/bench-train-NOTES.md);
# runs from /root/snap, a `git archive HEAD` copy of the code carried as .gpu-snap.
# work.sh SECONDS STEP...  (runs in /root/snap, the committed code; JSON lines to $OUT/bench-train.jsonl)
set -u -o pipefail
out=${OUT:?}; total=${1:?}; shift
cd /root/snap || exit 3
export PYTHONPATH=$PWD PYTHONUNBUFFERED=1
nvidia-smi > "$out/nvidia-smi.txt" 2>&1
end=$(( $(date +%s) + total ))
step() {  # step MAX NAME CLI-ARGS...
  local t=$1 name=$2; shift 2
  local l=$(( end - $(date +%s) )); (( l < t )) && t=$l
  if (( t < 40 )); then echo "== $name skipped ($t s left)" | tee -a "$out/log.txt"; return; fi
  echo "== $name start $(date +%T) timeout $t: fac $*" | tee -a "$out/log.txt"
  local t0=$(date +%s)
  timeout "$t" python -m fac_jax.cli "$@" 2> >(tee -a "$out/stderr.txt" | grep -E "Error|error|Traceback" >&2) \
    | tee -a "$out/raw.txt" | grep --line-buffered '^{' \
    | sed -u "s/^{/{\"step\": \"$name\", /" | tee -a "$out/bench-train.jsonl"
  echo "== $name end rc=${PIPESTATUS[0]} $(( $(date +%s) - t0 )) s" | tee -a "$out/log.txt"
}
for s in "$@"; do case $s in
  check) python -c 'import mujoco, warp, tyro, tensorboardX, trimesh, jax; from mujoco import mjx; from mujoco.mjx.warp import render_context; print("mujoco", mujoco.__version__, "warp", warp.__version__, "jax", jax.__version__, jax.devices())' 2>&1 | tail -3 | tee -a "$out/log.txt" ;;
  pixprof) step 330 pixprof bench train --task drawer-close --obs pixels --runs --iterations 40 --profile /tmp/fac-trace ;;
  envprof) step 100 envprof bench env --task drawer-open --impl warp --obs pixels --num-envs 16384 --steps 10 --profile /tmp/fac-trace-env ;;
  state) step 330 state bench train --task drawer-close --obs state --runs 1 16 64 --iterations 100 ;;
  state64) step 200 state64 bench train --task drawer-close --obs state --runs 64 --iterations 100 ;;
  stateprof) step 220 stateprof bench train --task drawer-close --obs state --runs --iterations 100 --profile /tmp/fac-trace-state ;;
  pix1) step 260 pix1 bench train --task drawer-close --obs pixels --runs 1 --iterations 100 ;;
esac; done
f=$(find /tmp/fac-trace /tmp/fac-trace-state -name '*.trace.json.gz' 2>/dev/null)
[[ -n $f ]] && tar czf "$out/traces.tgz" $f 2>/dev/null && (( $(stat -c %s "$out/traces.tgz") > 15000000 )) && rm -f "$out/traces.tgz"
ls -la "$out"
exit 0
