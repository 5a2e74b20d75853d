#!/usr/bin/env bash
# The default case over 13 seed pairs (docs/results.md, "Whether that is the estimate or the
# seed"): cases/couette-default.toml with the case's own seeds and seed pairs S (MD seed S, DPD
# S + 100), S = 3…6 and 11…18; reports L∞ against total_se_rel per run. One run at a time by
# default.
#   bench/seed-default.sh
#   SEEDS="own 3" bench/seed-default.sh
# Environment: SEEDS (default "own 3 4 5 6 11 12 13 14 15 16 17 18"), CASE (default
# couette-default), JOBS (default 1), and COUPLER, CASES_DIR, OUT as in bench/runs-common.sh.
set -euo pipefail
source "$(dirname "$0")/runs-common.sh"
SEEDS=${SEEDS:-own 3 4 5 6 11 12 13 14 15 16 17 18}
CASE=${CASE:-couette-default}
JOBS=${JOBS:-1}
require_coupler
tags=()
for s in $SEEDS; do
  tag="$CASE-seed-$s"
  tags+=("$tag")
  throttle
  # shellcheck disable=SC2046 # seed_sets yields separate words on purpose
  run_one "$tag" "$CASE" $(seed_sets "$s") &
done
wait
summarise "${tags[@]}"
