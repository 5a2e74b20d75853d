#!/bin/bash
# One level finer at the singular lid corner (L, L) of the Re = 100 reference: runs
# cases/ns-cavity-corner-re100-finer-corner.toml (make-corner.sh's 200^2 L-shape and h = 0.05
# square [42,50]^2, the square now minus [47.5,50]^2, which a third NS square [46,50]^2 at
# h = 0.025 covers) and rewrites the rows of reference/cavity-corner/re100/dd.csv with x >= 47
# (the points the h = 0.025 square owns, within 4.3 of the corner) from it; their grid_change
# becomes the change from the h = 0.05 rows make-corner.sh wrote (/ V). The other rows stay.
#   reference/cavity-corner/make-tip.sh [WORKDIR]     (after make-corner.sh and
#   cargo build --release -p coupler -p ns-solver; ~1 h on one core: 1e8 cell-steps per
#   exchange, about 50 exchanges)
# A run folder already in WORKDIR (default runs/reference-cavity-corner) is reused.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
work=${1:-$root/runs/reference-cavity-corner}
case_file=$root/cases/ns-cavity-corner-re100-finer-corner.toml
coupler=$root/target/release/coupler
ref=$root/reference/cavity-corner/re100/dd.csv
dir=$work/corner-h0025
mkdir -p "$work"
if [ ! -f "$dir/summary.json" ]; then
  # a long deadline: the reference runs are often run niced beside other work
  "$coupler" run "$case_file" --out "$dir" --clear --quiet --set schedule.timeout_s=300
fi
grep -q '"status": "converged"' "$dir/summary.json" || { echo "$dir did not converge" >&2; exit 1; }
if grep -q '^# tip rows' "$ref"; then
  echo "$ref already holds the h = 0.025 rows (make-corner.sh first to redo them)" >&2; exit 1
fi
lid=1.08
tmp=$(mktemp)
{
  grep '^#' "$ref" || true
  echo "# tip rows (x >= 47): $(basename "$case_file") with the lid-corner square at h = 0.025; their grid_change is the change from the h = 0.05 rows (reference/cavity-corner/make-tip.sh)"
  echo "s,x,y,u,v,grid_change"
  paste -d, <(grep -v '^#' "$ref" | tail -n +2) <(tail -n +2 "$dir/dd.csv") |
    awk -F, -v V=$lid '{
      if ($1 != $7) { print "stations differ at " $1 > "/dev/stderr"; exit 1 }
      if ($2 + 0 < 47) { print $1 "," $2 "," $3 "," $4 "," $5 "," $6; next }
      du = $10 - $4; if (du < 0) du = -du; dv = $11 - $5; if (dv < 0) dv = -dv;
      d = (du > dv ? du : dv) / V;
      printf "%s,%s,%s,%s,%s,%.3e\n", $7, $8, $9, $10, $11, d }'
} > "$tmp"
mv "$tmp" "$ref"
awk -F, -v L=50 '!/^#/ && $1 != "s" { r = sqrt((L - $2)^2 + (L - $3)^2); if (r > 1 && $6 > m) { m = $6; s = $1; at = r } }
  END { printf "%s: largest grid change beyond r_c = 1 of the lid corner %.3e V at s = %s (%.2f from the corner)\n", FILENAME, m, s, at }' "$ref"
