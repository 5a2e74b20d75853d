#!/usr/bin/env bash
# Replicas against threads on the same cores (issue 14 item 3): for each seed pair, a case run
#   k1:    as it is (each particle region one process on all cores),
#   k2:    both particle regions as 2 replicas (each replica on cores/2 threads),
#   k1x2:  one process each, with the averaging phase twice as long (the particle work of k2),
# interleaved so that the three see the same machine; prints one CSV line per run (errors
# from summary.json, wall time of the whole run).
# usage: bench/replicas-vs-threads.sh CASE OUTDIR "SEEDS" [--set KEY=VALUE ...]
#   e.g. bench/replicas-vs-threads.sh cases/couette-small.toml /tmp/rep "1 3 5 7"
set -euo pipefail
case_file=$1; out=$2; seeds=$3; shift 3
coupler=${COUPLER:-target/release/coupler}
windows=$("$coupler" check "$case_file" "$@" | sed -n 's/^phase average *τ = [^,]*, ≤ \([0-9]*\) iterations.*/\1/p')
mkdir -p "$out"
echo "config,seed,wall_s,linf_rel,l2_rel,total_se_rel,profile_se_rel,slow_mode_rel,noise_rel"
for s in $seeds; do
  for cfg in k1 k2 k1x2; do
    extra=(--set "region.md.particles.seed=$s" --set "region.dpd.particles.seed=$((s + 1))")
    case $cfg in
      k2) extra+=(--set region.md.replicas=2 --set region.dpd.replicas=2) ;;
      k1x2) extra+=(--set "phase.average.max_iterations=$((2 * windows))") ;;
    esac
    dir="$out/$cfg-seed$s"
    rm -rf "$dir"
    t0=$(date +%s.%N)
    "$coupler" run "$case_file" --out "$dir" --quiet "$@" "${extra[@]}" >/dev/null 2>&1 || true
    t1=$(date +%s.%N)
    python3 - "$dir/summary.json" "$cfg" "$s" "$(echo "$t1 - $t0" | bc)" <<'PY'
import json, sys
p, cfg, seed, wall = sys.argv[1:]
e = next(iter(json.load(open(p))["errors"].values()))
print(",".join([cfg, seed, f"{float(wall):.1f}"] + [f"{e.get(k, float('nan')):.5f}" for k in
      ["linf_rel", "l2_rel", "total_se_rel", "profile_se_rel", "slow_mode_rel", "noise_rel"]]))
PY
  done
done
