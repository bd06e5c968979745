#!/usr/bin/env bash
# fac-jax's GPU benchmarks in one command, for any machine with an NVIDIA GPU:
#
#   bash experiments/gpu/bench.sh RESULTS_DIR [STEP...]
#
# Steps (default: all, in this order), each under its own timeout so one hang cannot eat the rest:
#   warmup   a tiny pixel `fac bench env`: a fresh machine's first Warp program builds Warp's
#            kernels (1-3 min); the kernel cache is then kept as RESULTS_DIR/warp-cache.tgz
#   pix1     `fac bench train` pixels, 1 run            pixR    16 vmapped pixel runs
#   drqv2    experiments/drqv2_update_bench.py: the official DrQ-v2 update (from DRQV2_DIR, a
#            copy of facebookresearch/drqv2) beside ours, 1 and 16 runs, float32 and bf16
#   official the official DrQ-v2 update alone (one run, float32), to re-time it beside an
#            earlier `drqv2` step's numbers of ours
#   state    `fac bench train` state: 1, 16, 64 vmapped runs
#   pix1bf / pixRbf   pix1 / pixR with the bf16 encoder
#   lazy     experiments/lazy_reset_bench.py: vmapped runs with resets every step beside resets
#            taken across runs (pixels 16 runs, state 64), side by side
#   prof     `--profile` of one pixel run: GPU seconds per part of an iteration (encoder
#            forward / backward, MLPs, optimizer, replay gather and augmentation, Warp physics,
#            rendering, priors, ...), host gaps, the update's roofline; the trace and the
#            program's HLO are kept as RESULTS_DIR/prof-N.trace.json.gz, prof-N.hlo.txt.gz
#   profR    the same of 16 vmapped pixel runs (what costs more per run than one run alone)
#   determinism  experiments/determinism.py: the same short state and pixel run twice with one
#            seed (and the env batch alone twice), then again with XLA's deterministic ops
#   conv     experiments/conv_bench.py: the encoder's value and gradient (256 images, 512 more
#            without gradient, as in an update) with each of fac_jax.conv's GPU forms, float32
#            and bf16; then our whole pixel update (drqv2_update_bench.py) with each form, 1 and
#            16 runs (needs no MuJoCo or Warp)
#   par      experiments/parallel_bench.py: 1 and PAR (default 4) processes of one pixel run
#            each, side by side on the GPU, timed together (the sweep's PARALLEL); parS the
#            same with state runs (16 vmapped in each process)
#   prec     our pixel update alone (1 run, float32) under jax_default_matmul_precision
#            default / tensorfloat32 / highest: is TF32 on, and what it is worth
# Results: RESULTS_DIR/bench.jsonl (one JSON line per measurement, with "step", "commit", "date"),
# RESULTS_DIR/log.txt (step times), RESULTS_DIR/stderr.txt, RESULTS_DIR/nvidia-smi.txt.
# Environment: BENCH_SET (config overrides for the `fac bench train` steps, e.g.
# "agent.encoder_conv=s2d"; the JSON lines name encoder_dtype and encoder_conv), BENCH_SECONDS (whole budget, default 3600; a step that would pass it is cut to
# what is left, and skipped under 40 s), DRQV2_DIR (default .ref/drqv2), WARP_CACHE (an
# archive made by an earlier run, restored into ~/.cache/warp first), FAC_COMMIT (the
# commit measured, where this is no git checkout).
set -u -o pipefail
results=${1:?usage: bench.sh RESULTS_DIR [STEP...]}; shift
steps=${*:-warmup lazy pix1 pixR drqv2 state pix1bf pixRbf prof profR official determinism prec conv par parS}
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$results"; results=$(cd "$results" && pwd)
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
commit=${FAC_COMMIT:-$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)}
end=$(( $(date +%s) + ${BENCH_SECONDS:-3600} ))
drqv2=${DRQV2_DIR:-$here/.ref/drqv2}
nvidia-smi > "$results/nvidia-smi.txt" 2>&1
if [[ -n ${WARP_CACHE:-} && -f $WARP_CACHE ]]; then
  mkdir -p ~/.cache/warp && tar -C ~/.cache/warp -xzf "$WARP_CACHE" && echo "warp cache restored"
fi

run() {  # run MAX_SECONDS NAME COMMAND...: JSON lines tagged, the rest to stderr.txt
  local t=$1 name=$2; shift 2
  local left=$(( end - $(date +%s) )); (( left < t )) && t=$left
  if (( t < 40 )); then echo "== $name skipped ($t s left)" | tee -a "$results/log.txt"; return; fi
  local shown="$*"; [[ -n ${tr:-} ]] && shown=${shown//"$tr"/TRACE_DIR}  # no machine paths
  echo "== $name start $(date -u +%T) timeout $t s: $shown" | tee -a "$results/log.txt"
  local t0=$(date +%s) tag="\"step\": \"$name\", \"commit\": \"$commit\", \"date\": \"$(date -u +%F)\", "
  (cd "$here" && timeout "$t" "$@") 2> >(tee -a "$results/stderr.txt" | grep -E "Error|Traceback" >&2) \
    | grep --line-buffered '^{' | sed -u "s/^{/{$tag/" | tee -a "$results/bench.jsonl"
  echo "== $name end rc=${PIPESTATUS[0]} $(( $(date +%s) - t0 )) s" | tee -a "$results/log.txt"
}
fac() { echo python -m fac_jax.cli "$@"; }
keep_trace() {  # keep_trace TRACE_DIR NAME: the newest trace and the program's HLO, for reading later
  local t; t=$(find "$1" -name '*trace.json.gz' -printf '%T@ %p\n' 2>/dev/null | sort -n | tail -1)
  [[ -n $t ]] && cp "${t#* }" "$results/$2.trace.json.gz"
  [[ -f $1/program.hlo.txt.gz ]] && cp "$1/program.hlo.txt.gz" "$results/$2.hlo.txt.gz"; true
}
px="bench train --task drawer-close --obs-type pixels --set ${BENCH_SET:-}"  # --set ends it
bf="agent.encoder_dtype=bfloat16"
for s in $steps; do case $s in
  warmup) run 240 warmup $(fac bench env --task drawer-close --impl warp --obs-type pixels \
            --num-envs 16 --steps 2)
          [[ -d ~/.cache/warp ]] && tar -C ~/.cache/warp -czf "$results/warp-cache.tgz" . ;;
  pix1)   run 300 pix1 $(fac $px --runs 1 --iterations 100) ;;  # pays Warp's build if first
  pixR)   run 240 pixR $(fac $px --runs 16 --iterations 30) ;;
  pix1bf) run 150 pix1bf $(fac $px $bf --runs 1 --iterations 100) ;;
  pixRbf) run 240 pixRbf $(fac $px $bf --runs 16 --iterations 30) ;;
  lazy)   run 300 lazy bash -c "python experiments/lazy_reset_bench.py --obs-type pixels --runs 16 \
            --iterations 20 --repeats 1 && python experiments/lazy_reset_bench.py --runs 64 \
            --iterations 63 --repeats 1" ;;
  prof)   tr=$(mktemp -d); run 200 prof $(fac $px --runs --iterations 10 --profile "$tr")
          keep_trace "$tr" prof-1 ;;
  profR)  tr=$(mktemp -d); run 300 profR $(fac $px --runs --profile-runs 16 --iterations 4 \
            --profile "$tr")
          keep_trace "$tr" prof-16 ;;
  determinism) run 300 determinism python experiments/determinism.py --obs-type state pixels \
            --iterations 300
          XLA_FLAGS="${XLA_FLAGS:-} --xla_gpu_deterministic_ops=true" run 300 determinism-xla \
            python experiments/determinism.py --obs-type state pixels --iterations 300 ;;
  prec)   for p in default tensorfloat32 highest; do
            JAX_DEFAULT_MATMUL_PRECISION=$p run 120 prec-$p python \
              experiments/drqv2_update_bench.py --runs 1 --encoder-dtype float32 --repeats 2
          done ;;
  conv)   for d in float32 bfloat16; do
            run 150 conv-$d python experiments/conv_bench.py --batch 256 --rest 512 --steps 8 \
              --forms autodiff s2d patches im2col --encoder-dtype $d
          done
          run 360 conv-update python experiments/drqv2_update_bench.py --runs 1 16 --repeats 2 \
            --encoder-conv autodiff s2d patches im2col ;;
  par)    run 420 par python experiments/parallel_bench.py --processes 1 ${PAR:-4} --runs 1 \
            --iterations 100 --set obs_type=pixels ${BENCH_SET:-} ;;
  parS)   run 300 parS python experiments/parallel_bench.py --processes 1 ${PAR:-4} --runs 16 \
            --iterations 100 --set obs_type=state ${BENCH_SET:-} ;;
  state)  run 240 state $(fac bench train --task drawer-close --obs-type state --runs 1 16 64 \
            --iterations 100 --set ${BENCH_SET:-}) ;;
  drqv2)  if [[ -f $drqv2/drqv2.py ]]; then d="--drqv2-dir $drqv2"
          else d=""; echo "no drqv2.py in $drqv2: ours only" | tee -a "$results/log.txt"; fi
          export DRQV2_COMMIT=$(cat "$drqv2/COMMIT" 2>/dev/null)
          run 200 drqv2 python \
            experiments/drqv2_update_bench.py $d --runs 1 16 --encoder-dtype float32 bfloat16 ;;
  official) export DRQV2_COMMIT=$(cat "$drqv2/COMMIT" 2>/dev/null)
          run 150 official python experiments/drqv2_update_bench.py --drqv2-dir "$drqv2" \
            --runs 1 --official-only ;;
  *) echo "unknown step $s (known: warmup lazy pix1 pixR pix1bf pixRbf prof profR state drqv2 official determinism prec conv par parS)" >&2
     exit 2 ;;
esac; done
ls -la "$results" >> "$results/log.txt"
