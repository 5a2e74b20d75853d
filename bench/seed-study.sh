#!/usr/bin/env bash
# The slow-mode validation of docs/results.md ("Validation over the 8 seed pairs"): the
# transients of couette-small and poiseuille-small over seed pairs S (MD seed S, DPD S + 100),
# one region thread each, averaging cut to AVERAGE_ITERATIONS exchanges; reports σ_s
# (slow_mode_rel) and τ_s (slow_mode_time) per run. One run at a time by default.
#   bench/seed-study.sh                     # S = 1…8, both cases
#   SEEDS="1 2" CASES=couette-small bench/seed-study.sh
# Environment: SEEDS (default 1…8), CASES (default couette-small poiseuille-small),
# AVERAGE_ITERATIONS (default 1), MODE (boundary_values, default window), JOBS (default 1),
# and COUPLER, CASES_DIR, OUT as in bench/runs-common.sh.
set -euo pipefail
source "$(dirname "$0")/runs-common.sh"
SEEDS=${SEEDS:-1 2 3 4 5 6 7 8}
CASES=${CASES:-couette-small poiseuille-small}
AVERAGE_ITERATIONS=${AVERAGE_ITERATIONS:-1}
MODE=${MODE:-window}
JOBS=${JOBS:-1}
require_coupler
tags=()
for case in $CASES; do
  for s in $SEEDS; do
    tag="$case-seed-$s"
    tags+=("$tag")
    throttle
    # shellcheck disable=SC2046 # seed_sets yields separate words on purpose
    run_one "$tag" "$case" --set region.md.particles.threads=1 --set region.dpd.particles.threads=1 \
      $(seed_sets "$s") --set phase.average.boundary_values="$MODE" \
      --set phase.average.max_iterations="$AVERAGE_ITERATIONS" &
  done
done
wait
summarise "${tags[@]}"
