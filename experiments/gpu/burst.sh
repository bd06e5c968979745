#!/usr/bin/env bash
# One GPU session's measurements (README tables). Phases, each one `run` call:
#   bench        env steps/s: drawer-open warp state/pixels at 1024-16384 envs, all tasks warp state
#   bench-jax    the same grid for MJX's JAX backend (state only; it cannot render)
#   train TASK   FAC from pixels, 100k frames, eval curve in $OUT/TASK/metrics.csv
#   bench-train  `fac bench train`: state (1 and 15 vmapped runs) and a pixel profile
#   bench-tasks  hammer on both backends and the JAX backend on every task
#   plan         the sweeps, then state `bench train`, then bench-tasks, in one time box
#   sweep GRID TASK...  `fac sweep` at the paper's budget (state obs) into a folder that stays
#                on the machine, so a call that runs out of time resumes in the next one;
#                each call archives the results (not the checkpoints) to $OUT/GRID.tgz
# Every step has its own timeout so one slow size cannot eat the call.
# Wheels (cp312; ../shared/tools/device-wheels .wheels/g3 PKG==VER ...): mujoco==3.17.0
# mujoco-mjx==3.17.0 warp-lang==1.18.0 tyro==1.0.17 typeguard==4.7.0 docstring-parser==0.18.0
# glfw==2.11.1 trimesh==5.2.5 tensorboardx==2.6.5 pyopengl==4.0.0 websockets==17.4 (mujoco
# 3.17 needs websockets, which the image lacks); three parts, stashed in back-to-back calls,
# the last one together with the phase.
set -u
out=${OUT:?set OUT}; export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH}
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader > "$out/gpu.txt" 2>&1
bench() {  # bench SECONDS ARGS...
  local t=$1; shift
  timeout "$t" python -m fac_jax.cli bench env "$@" 2>>"$out/bench.log" | tee -a "$out/bench.jsonl"
}
case ${1:?phase} in
  bench)
    bench 240 --task drawer-open --impl warp --obs state --num-envs 1024 4096 16384 --steps 50
    bench 150 --task drawer-open --impl warp --obs pixels --num-envs 1024 4096 --steps 20
    for t in drawer-close button-press-topdown window-close door-open door-unlock bin-picking; do
      bench 60 --task "$t" --impl warp --obs state --num-envs 4096 --steps 50
    done ;;
  bench-jax)
    bench 400 --task drawer-open --impl jax --obs state --num-envs 1024 4096 16384 --steps 50 ;;
  bench-train)  # most wanted first: the pixel profile, the env render profile, state
    train_bench() {  # train_bench SECONDS ARGS...
      local t=$1; shift
      timeout "$t" python -m fac_jax.cli bench train --task drawer-close "$@" \
        2>>"$out/bench.log" | grep '^{' | tee -a "$out/bench-train.jsonl"
    }
    train_bench "${PIX_S:-300}" --obs pixels --runs --iterations 40 --profile /tmp/fac-trace
    bench 60 --task drawer-open --impl warp --obs pixels --num-envs 16384 --steps 10 \
      --profile /tmp/fac-trace-env
    train_bench 300 --obs state --runs 1 16 64 --iterations 100
    train_bench 200 --obs state --runs --iterations 100 --profile /tmp/fac-trace-state ;;
  sweep)
    grid=${2:?grid}; shift 2
    dir=/tmp/fac-sweeps/$grid
    timeout "${SWEEP_S:-540}" python -m fac_jax.cli sweep "$grid" --tasks "$@" --out "$dir" \
      2>>"$out/sweep.log" | grep '^{' | tail -60
    # $OUT returns at most 8 files, 2 folders deep: one archive per grid
    tar -C "$dir" --exclude=programs -czf "$out/$grid.tgz" . ;;
  plan)  # what is still missing, most wanted first, inside ${PLAN_S:-570} s; rerun to resume
    end=$(( $(date +%s) + ${PLAN_S:-570} ))
    left() { echo $(( end - $(date +%s) )); }
    for grid in prior-ablation policy-noise; do
      (( $(left) > 40 )) || break
      SWEEP_S=$(( $(left) - 15 )) bash "$0" sweep "$grid" drawer-close door-open
    done
    if (( $(left) > 120 )); then
      timeout $(( $(left) - 60 )) python -m fac_jax.cli bench train --task drawer-close --obs state \
        --runs 1 15 --iterations 100 2>>"$out/bench.log" | grep '^{' | tee -a "$out/bench-train.jsonl"
    fi
    if (( $(left) > 150 )); then bash "$0" bench-tasks; fi ;;
  bench-tasks)  # hammer on both backends, the JAX backend on every task (4096 envs, state)
    bench 60 --task hammer --impl warp --obs state --num-envs 4096 --steps 50
    tasks="hammer drawer-close button-press-topdown window-close door-open door-unlock bin-picking"
    export JAX_COMPILATION_CACHE_DIR=/tmp/jax-cache
    for t in $tasks; do  # compile all in parallel into the cache (timings discarded)
      XLA_PYTHON_CLIENT_PREALLOCATE=false timeout 240 python -m fac_jax.cli bench env --task "$t" \
        --impl jax --obs state --num-envs 4096 --steps 50 >/dev/null 2>>"$out/bench.log" &
    done; wait
    for t in $tasks; do bench 60 --task "$t" --impl jax --obs state --num-envs 4096 --steps 50; done ;;
  train)
    task=${2:?task}
    timeout "${TRAIN_S:-560}" python -m fac_jax.cli train --task "$task" --obs pixels \
      --out "$out/$task" --no-video 2>&1 | tail -40 ;;
esac
