#!/usr/bin/env bash
# Interleaved A/B of two builds of one particle solver on a periodic box (its `bench` command):
# the best and median particle-steps/s of the base and the new binary, run in turns so that the
# machine's load hits both alike (docs/lammps-comparison.md, "against the previous commit").
#   bench/ab-binaries.sh REPS STEPS BOX THREADS [bench options...]
#   BASE_BIN=target/ab-base/release/dpd-solver bench/ab-binaries.sh 3 2000 20,10,4 2 --fluid table1 --k 1
# Environment: SOLVER (dpd-solver or md-solver, default dpd-solver), NEW_BIN (default
# target/release/$SOLVER of this repository), BASE_BIN (default target/ab-base/release/$SOLVER).
# A base build of commit REV:
#   git worktree add ../td-base REV
#   cargo build --release --manifest-path ../td-base/Cargo.toml --target-dir target/ab-base -p "$SOLVER"
set -euo pipefail
if [ $# -lt 4 ]; then
  sed -n '5,6p' "$0" >&2
  exit 2
fi
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SOLVER=${SOLVER:-dpd-solver}
NEW_BIN=${NEW_BIN:-$ROOT/target/release/$SOLVER}
BASE_BIN=${BASE_BIN:-$ROOT/target/ab-base/release/$SOLVER}
for b in "$BASE_BIN" "$NEW_BIN"; do
  [ -x "$b" ] || { echo "$(basename "$0"): no binary at $b (see the build lines above)" >&2; exit 2; }
done
reps=$1 steps=$2 box=$3 th=$4
shift 4
for _ in $(seq "$reps"); do
  for side in base new; do
    bin=$BASE_BIN
    [ "$side" = new ] && bin=$NEW_BIN
    "$bin" bench "$@" --box "$box" --steps "$steps" --warmup 100 --threads "$th" --json |
      python3 -c "import json,sys; d=json.load(sys.stdin); print('$side', d['particle_steps_per_s']/1e6)"
  done
done | python3 -c "
import sys, statistics as st
d = {}
for l in sys.stdin:
    k, v = l.split(); d.setdefault(k, []).append(float(v))
for k, v in d.items():
    print(f'{k:5s} best {max(v):.3f}  median {st.median(v):.3f} M particle-steps/s  ({len(v)} runs)')"
