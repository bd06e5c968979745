#!/usr/bin/env bash
# The VIP value prior trained on prior rollouts of the paper's eight tasks, for any machine with
# an NVIDIA GPU or a CPU (the shipped pixel fit: 12 minutes on 2 cores, docs/results.md):
#
#   bash experiments/gpu/vip.sh RESULTS_DIR
#
# Writes RESULTS_DIR/vip.msgpack (pixels) and RESULTS_DIR/vip-state.msgpack (the shipped names,
# `--prior.value vip` / `vip-state`) and, beside each, its record (.json: training
# episodes per task, final loss, and the held-out progress ranking per task: Spearman's rho of
# V against the step index on the successful ones of 16 held-out rollouts). Each fit under its own timeout;
# one JSON line each in RESULTS_DIR/vip.jsonl. Ship a fit with
#   cp RESULTS_DIR/vip.msgpack RESULTS_DIR/vip.json priors/weights/
# Environment: OBS (default: pixels state), TIMEOUT (540 s per fit), EPISODES (32), STEPS
# (16000, the shipped state VIP's: docs/results.md).
set -u -o pipefail
dir=${1:?usage: vip.sh RESULTS_DIR}
here=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$dir"; dir=$(cd "$dir" && pwd)
export PYTHONUNBUFFERED=1 PYTHONPATH=$here${PYTHONPATH:+:$PYTHONPATH}
tasks="drawer-open drawer-close button-press-topdown window-close door-open door-unlock
  bin-picking hammer"
for obs in ${OBS:-pixels state}; do
  name=vip; [[ $obs == state ]] && name=vip-state
  echo "== vip $obs start $(date -u +%T)" | tee -a "$dir/log.txt"
  (cd "$here" && timeout "${TIMEOUT:-540}" python -m priors.vip --obs-type "$obs" --tasks $tasks \
     --episodes "${EPISODES:-32}" --steps "${STEPS:-16000}" --out "$dir/$name.msgpack") \
    2>> "$dir/stderr.txt" | grep --line-buffered '^{' | tee -a "$dir/vip.jsonl"
  echo "== vip $obs end rc=${PIPESTATUS[0]} $(date -u +%T)" | tee -a "$dir/log.txt"
done
