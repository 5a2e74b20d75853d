#!/usr/bin/env bash
# The paper-size triple-decker channels (docs/results.md, "Paper-size triple-decker channels
# with "window", three seed pairs each"): cases/couette.toml and cases/poiseuille.toml with one
# thread per particle region, boundary_values = "window", the cases' own seeds and seed pairs
# S = 1, 2 (MD seed S, DPD S + 100); two runs at a time on 2 cores. ~400–500 s per run there.
#   bench/paper-runs.sh
#   SEEDS=own CASES=couette bench/paper-runs.sh
# Environment: SEEDS (default "own 1 2"), CASES (default "couette poiseuille"), MODE
# (boundary_values, default window; empty: the case's own), JOBS (default 2), and COUPLER,
# CASES_DIR, OUT as in bench/runs-common.sh.
set -euo pipefail
source "$(dirname "$0")/runs-common.sh"
SEEDS=${SEEDS-own 1 2}
CASES=${CASES:-couette poiseuille}
MODE=${MODE-window}
JOBS=${JOBS:-2}
require_coupler
mode_set=()
if [ -n "$MODE" ]; then
  mode_set=(--set "phase.average.boundary_values=$MODE")
fi
tags=()
for s in $SEEDS; do
  for case in $CASES; do
    tag="$case-seed-$s"
    tags+=("$tag")
    throttle
    # shellcheck disable=SC2046 # seed_sets yields separate words on purpose
    run_one "$tag" "$case" --set region.md.particles.threads=1 --set region.dpd.particles.threads=1 \
      "${mode_set[@]}" $(seed_sets "$s") &
  done
done
wait
summarise "${tags[@]}"
