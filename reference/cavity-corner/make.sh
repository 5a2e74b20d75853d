#!/bin/bash
# Builds the fine NS reference of the corner cavity at one Reynolds number: runs
# cases/ns-cavity-corner-reRE-fine.toml on its 256² grid and on 128², and writes
# reference/cavity-corner/reRE/{vv,dd}.csv: the 256² profile with, per point, the change
# from 128² relative to the lid speed (`grid_change`).
#   reference/cavity-corner/make.sh RE [WORKDIR]      (RE = 100 or 50; after
#   cargo build --release -p coupler -p ns-solver; ~15 min on 2 cores per RE)
# Run folders already in WORKDIR (default runs/reference-cavity-corner) are reused.
set -euo pipefail
if [ $# -lt 1 ]; then
  sed -n '2,8p' "$0" >&2
  exit 2
fi
re=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
work=${2:-$root/runs/reference-cavity-corner}
case_file=$root/cases/ns-cavity-corner-re$re-fine.toml
coupler=$root/target/release/coupler
out=$root/reference/cavity-corner/re$re
mkdir -p "$work" "$out"
run() { # run folder, extra --set arguments
  local dir=$1; shift
  if [ ! -f "$dir/summary.json" ]; then
    # a long deadline: the reference runs are often run niced beside other work
    "$coupler" run "$case_file" --out "$dir" --clear --quiet --set schedule.timeout_s=300 "$@"
  fi
  grep -q '"status": "converged"' "$dir/summary.json" || { echo "$dir did not converge" >&2; exit 1; }
}
run "$work/re$re-256"
run "$work/re$re-128" --set region.cavity.ns.nx=128 --set region.cavity.ns.ny=128 \
  --set region.cavity.dt=0.16
lid=1.08
for cut in vv dd vm; do
  [ -f "$work/re$re-256/$cut.csv" ] || continue
  {
    echo "# source: ns-solver (triple-decker), steady lid-driven cavity L = 50, lid V = $lid, Re = $re, 256x256 MAC grid: $(basename "$case_file"), cut $cut"
    echo "# grid_change: max(|u_256 - u_128|, |v_256 - v_128|) / V at the point (the same case on 128x128, dt 0.16)"
    echo "# made by reference/cavity-corner/make.sh $re"
    echo "s,x,y,u,v,grid_change"
    paste -d, "$work/re$re-256/$cut.csv" "$work/re$re-128/$cut.csv" | tail -n +2 |
      awk -F, -v V=$lid '{
        if ($1 != $6) { print "stations differ: " $1 " vs " $6 > "/dev/stderr"; exit 1 }
        du = $4 - $9; if (du < 0) du = -du; dv = $5 - $10; if (dv < 0) dv = -dv;
        d = (du > dv ? du : dv) / V;
        printf "%s,%s,%s,%s,%s,%.3e\n", $1, $2, $3, $4, $5, d }'
  } > "$out/$cut.csv"
  awk -F, '!/^#/ && NR > 4 { if ($6 > m) { m = $6; s = $1 } } END { printf "%s: largest grid change %.3e V at s = %s\n", FILENAME, m, s }' "$out/$cut.csv"
done
