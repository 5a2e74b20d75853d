#!/bin/bash
# Interleaved A/B of the kernels of one solver binary on a periodic box: prints the best and
# median particle-steps/s of each. MODES lists the TRIPLE_DECKER_SIMD values to run (default
# "on,off": the fastest kernel this CPU runs, and the scalar one; e.g. MODES=off,avx2).
#   bench/ab-kernels.sh BIN REPS STEPS BOX THREADS [bench options...]
#   MODES=off,avx2 bench/ab-kernels.sh target/release/dpd-solver 3 1000 50,25,10 2 --fluid table1 --k 1
set -euo pipefail
if [ $# -lt 5 ]; then
  sed -n '2,6p' "$0" >&2
  exit 2
fi
bin=$1; reps=$2; steps=$3; box=$4; th=$5; shift 5
modes=${MODES:-on,off}
for _ in $(seq "$reps"); do
  for mode in ${modes//,/ }; do
    TRIPLE_DECKER_SIMD=$mode "$bin" bench "$@" --box "$box" --steps "$steps" --warmup 100 \
      --threads "$th" --json |
      python3 -c "import json,sys; d=json.load(sys.stdin); print(d['kernel'], d['particle_steps_per_s']/1e6)"
  done
done | python3 -c "
import sys, statistics as st
d = {}
for l in sys.stdin:
    k, v = l.split(); d.setdefault(k, []).append(float(v))
for k, v in d.items():
    print(f'{k:8s} best {max(v):.3f}  median {st.median(v):.3f} M particle-steps/s  ({len(v)} runs)')"
