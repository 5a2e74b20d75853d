#!/bin/bash
# Refines the Re = 100 reference near the singular lid corner (L, L): runs
# cases/ns-cavity-corner-re100-fine-corner.toml (the cavity as an L-shaped NS region minus
# [45,50]^2 on a 200^2 grid, plus an NS square [42,50]^2 over the corner) with the square at
# h = 0.1 and at h = 0.05, and rewrites the rows of reference/cavity-corner/re100/dd.csv with
# x >= 42 (inside the square) from the h = 0.05 run, their grid_change the change from h = 0.1
# (/ V). The other rows (and vv.csv) stay those of make.sh (256^2 against 128^2).
#   reference/cavity-corner/make-corner.sh [WORKDIR]     (after make.sh 100 and
#   cargo build --release -p coupler -p ns-solver; ~20 min on 2 idle cores for the two runs)
# Run folders already in WORKDIR (default runs/reference-cavity-corner) are reused.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-$root/runs/reference-cavity-corner}
case_file=$root/cases/ns-cavity-corner-re100-fine-corner.toml
coupler=$root/target/release/coupler
ref=$root/reference/cavity-corner/re100/dd.csv
mkdir -p "$work"
run() { # run folder, corner cells per side, corner dt
  local dir=$1 n=$2 dt=$3
  if [ ! -f "$dir/summary.json" ]; then
    # a long deadline: the reference runs are often run niced beside other work
    "$coupler" run "$case_file" --out "$dir" --clear --quiet --set schedule.timeout_s=300 \
      --set region.outer.ns.nx=200 --set region.outer.ns.ny=200 --set region.outer.dt=0.1 \
      --set region.corner.ns.nx="$n" --set region.corner.ns.ny="$n" --set region.corner.dt="$dt"
  fi
  grep -q '"status": "converged"' "$dir/summary.json" || { echo "$dir did not converge" >&2; exit 1; }
}
run "$work/corner-h010" 80 0.04
run "$work/corner-h005" 160 0.02
lid=1.08
tmp=$(mktemp)
{
  grep '^#' "$ref" | grep -v '^# corner rows' || true
  echo "# corner rows (x >= 42): $(basename "$case_file") with the corner square at h = 0.05 (200^2 outside); their grid_change is the change from h = 0.1 (reference/cavity-corner/make-corner.sh)"
  echo "s,x,y,u,v,grid_change"
  # the 256^2 rows, the corner-refined ones where x >= 42
  paste -d, <(grep -v '^#' "$ref" | tail -n +2) <(tail -n +2 "$work/corner-h005/dd.csv") \
    <(tail -n +2 "$work/corner-h010/dd.csv") |
    awk -F, -v V=$lid '{
      if ($1 != $7 || $1 != $12) { print "stations differ at " $1 > "/dev/stderr"; exit 1 }
      if ($2 + 0 < 42) { print $1 "," $2 "," $3 "," $4 "," $5 "," $6; next }
      du = $10 - $15; if (du < 0) du = -du; dv = $11 - $16; if (dv < 0) dv = -dv;
      d = (du > dv ? du : dv) / V;
      printf "%s,%s,%s,%s,%s,%.3e\n", $7, $8, $9, $10, $11, d }'
} > "$tmp"
mv "$tmp" "$ref"
awk -F, -v L=50 '!/^#/ && NR > 1 && $1 != "s" { r = sqrt((L - $2)^2 + (L - $3)^2); if (r > 1 && $6 > m) { m = $6; s = $1; at = r } }
  END { printf "%s: largest grid change beyond r_c = 1 of the lid corner %.3e V at s = %s (%.2f from the corner)\n", FILENAME, m, s, at }' "$ref"
