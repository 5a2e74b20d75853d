# Shared by the coupled-run scripts of bench/ (sourced, not run). Environment, all optional:
#   COUPLER    the coupler binary        (default: target/release/coupler of this repository)
#   CASES_DIR  where CASE.toml are read  (default: cases/ of this repository)
#   OUT        where run folders go      (default: runs/bench/<script name>/ of this repository)
#   JOBS       runs at a time            (default: the script's, as its figures were made)
# A run folder is OUT/TAG, its coupler output OUT/TAG.log; a summary table is printed at the end.

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
COUPLER=${COUPLER:-$ROOT/target/release/coupler}
CASES_DIR=${CASES_DIR:-$ROOT/cases}
OUT=${OUT:-$ROOT/runs/bench/$(basename "$0" .sh)}

require_coupler() {
  if [ ! -x "$COUPLER" ]; then
    echo "$(basename "$0"): no coupler at $COUPLER: run cargo build --release --workspace, or set COUPLER=PATH" >&2
    exit 2
  fi
  command -v python3 > /dev/null || { echo "$(basename "$0"): python3 is needed for the summary" >&2; exit 2; }
  mkdir -p "$OUT"
}

# seed_sets S: the --set flags of seed pair S (MD seed S, DPD seed S + 100); none for "own"
# (the case's own seeds).
seed_sets() {
  if [ "$1" != own ]; then
    echo "--set region.md.particles.seed=$1 --set region.dpd.particles.seed=$(($1 + 100))"
  fi
}

# run_one TAG CASE [coupler arguments...]: one `coupler run` of cases/CASE.toml into OUT/TAG.
run_one() {
  local tag=$1 case=$2
  shift 2
  echo "start  $tag: coupler run $case.toml $*"
  if "$COUPLER" run "$CASES_DIR/$case.toml" --out "$OUT/$tag" --clear --quiet "$@" \
    > "$OUT/$tag.log" 2>&1; then
    echo "done   $tag"
  else
    echo "FAILED $tag (see $OUT/$tag.log)" >&2
  fi
}

# throttle: block until fewer than JOBS runs started with `run_one ... &` are still running.
throttle() {
  while [ "$(jobs -rp | wc -l)" -ge "${JOBS:-1}" ]; do
    wait -n || true
  done
}

# summarise TAG...: one line per run from OUT/TAG/summary.json (cut `profile`).
summarise() {
  python3 - "$OUT" "$@" << 'PY'
import json, sys
out, tags = sys.argv[1], sys.argv[2:]
keys = ["linf_rel", "l2_rel", "total_se_rel", "slow_mode_rel", "slow_mode_time",
        "slow_mode_se_rel", "density_dev"]
print("%-28s %-15s %6s " % ("run", "status", "iter") + " ".join("%16s" % k for k in keys) + " %8s" % "wall_s")
def fmt(v):
    return "%16s" % ("-" if v is None else ("%.4g" % v if isinstance(v, (int, float)) else v))
for t in tags:
    try:
        s = json.load(open(f"{out}/{t}/summary.json"))
    except (OSError, ValueError) as e:
        print("%-28s no summary.json (%s)" % (t, e))
        continue
    e = s.get("errors", {}).get("profile", {})
    print("%-28s %-15s %6s " % (t, s.get("status"), s.get("iterations"))
          + " ".join(fmt(e.get(k)) for k in keys) + " %8.1f" % s.get("wall_s", 0.0))
PY
}
