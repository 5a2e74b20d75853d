#!/usr/bin/env bash
# The paper-size channels with the vector kernels and the chunked serve loop (docs/results.md,
# "The same two cases with the vector kernels"): cases/couette.toml and cases/poiseuille.toml,
# the cases' own seeds and their own boundary_values (the default "window"), one thread per
# particle region, the two at a time. Environment as bench/paper-runs.sh.
#   bench/paper-runs-own-seeds.sh
set -euo pipefail
export SEEDS=${SEEDS-own} MODE=${MODE-}
exec "$(dirname "$0")/paper-runs.sh" "$@"
