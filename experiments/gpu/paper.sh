#!/usr/bin/env bash
# The paper's simulated experiments at its budget, one after another, in time-boxed calls that
# resume, for any machine with an NVIDIA GPU:
#
#   TIME_LIMIT=540 bash experiments/gpu/paper.sh RESULTS_DIR [ENTRY...]
#
# Walks the queue below in order (or the ENTRYs named), each entry one `experiments/gpu/sweep.sh`
# (one process per program) into RESULTS_DIR/ENTRY/ (its sweep folder: RESULTS_DIR/ENTRY/sweeps/,
# archived as RESULTS_DIR/ENTRY/GRID.tgz). TIME_LIMIT (seconds) bounds the whole call: each
# entry gets the time left and stops at a checkpoint; the same command again resumes where it
# stopped. PARALLEL=N runs N of an entry's programs side by side (sweep.sh; on one H100 4-5
# made 202 state runs of 100k frames per hour of sweep time). A finished entry leaves
# RESULTS_DIR/ENTRY/complete and is skipped after. FIT=1 starts only programs expected to end
# inside the time left (sweep.sh), for a call after which the machine goes back.
# PROGRAMS="K K..." (sweep.sh) runs only those programs of each entry: name one entry with it.
# FROM=FOLDER[:FOLDER...] (committed sweep folders) seeds the entry whose finished runs they
# hold (sweep.sh). With DRY_RUN=1 it prints the sweeps it would run and runs nothing.
# The queue: the five state grids on the seven tasks other than bin-picking at 100k frames, then
# bin-picking at 1M frames (the paper's budget for it) on state, then the pixel `main` grid on
# the seven, door-open's one-at-a-time swaps (experiments/grids/door_open_swaps.py), and the
# pixel prior-ablation (door-open, window-close), policy-noise and success-noise (drawer-close,
# door-open) grids. An entry refused as bad input (rc 2, e.g. weights it needs are not shipped) is
# passed over; any other failure stops the call, and the next call retries that entry.
set -u -o pipefail
results=${1:?usage: paper.sh RESULTS_DIR [ENTRY...]}; shift
here=$(cd "$(dirname "$0")/../.." && pwd)
seven="drawer-open drawer-close button-press-topdown window-close door-open door-unlock hammer"
bin="--tasks bin-picking --frames 1000000"
declare -A GRID ARGS
order=()
add() { order+=("$1"); GRID[$1]=$2; ARGS[$1]=$3; }
add state-main main "--tasks $seven"
add state-prior-ablation prior-ablation "--tasks $seven"
add state-policy-noise policy-noise "--tasks $seven"
add state-success-noise success-noise "--tasks $seven"
add state-success-only success-only "--tasks $seven"
add state-main-bin-picking main "$bin"
add state-prior-ablation-bin-picking prior-ablation "$bin"
add state-policy-noise-bin-picking policy-noise "$bin"
add state-success-noise-bin-picking success-noise "$bin"
add state-success-only-bin-picking success-only "$bin"
add pixels-main main "--tasks $seven --set obs_type=pixels"
add pixels-door-open-swaps experiments/grids/door_open_swaps.py ""
add pixels-prior-ablation prior-ablation "--tasks door-open window-close --set obs_type=pixels"
add pixels-policy-noise policy-noise "--tasks drawer-close door-open --set obs_type=pixels"
add pixels-success-noise success-noise "--tasks drawer-close door-open --set obs_type=pixels"
entries=("$@"); (( ${#entries[@]} )) || entries=("${order[@]}")
for e in "${entries[@]}"; do
  [[ -n ${GRID[$e]:-} ]] || { echo "paper.sh: unknown entry $e; known: ${order[*]}" >&2; exit 2; }
done
end=$(( $(date +%s) + ${TIME_LIMIT:-0} ))
rc=0
for e in "${entries[@]}"; do
  dir=$results/$e
  [[ -f $dir/complete ]] && continue
  if [[ -n ${DRY_RUN:-} ]]; then
    echo "$e: fac sweep ${GRID[$e]} ${ARGS[$e]}"; continue
  fi
  left=
  if [[ -n ${TIME_LIMIT:-} ]]; then
    left=$(( end - $(date +%s) ))
    (( left < 120 )) && { echo "paper.sh: time limit before $e"; rc=3; break; }
  fi
  echo "== $e start $(date -u +%FT%T)"
  # shellcheck disable=SC2086  # ARGS holds several words
  TIME_LIMIT=$left bash "$here/experiments/gpu/sweep.sh" "$dir" "${GRID[$e]}" ${ARGS[$e]}
  r=$?
  echo "== $e rc=$r $(date -u +%FT%T)"
  if (( r == 0 )); then touch "$dir/complete"
  elif (( r == 2 )); then echo "paper.sh: $e refused (bad input, see $dir); next entry"; rc=2
  else rc=$r; break; fi
done
exit "$rc"
