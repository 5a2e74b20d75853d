#!/usr/bin/env bash
# Seed runs of the MD Table 2 viscosity (docs/calibration.md, "MD table2"), one core each,
# sequentially, niced.
#
#   bench/viscosity-md-table2.sh lammps LMP OUTDIR STEPS SEED...   # LAMMPS, bench/lammps/in.rp-md
#   bench/viscosity-md-table2.sh ours MD_SOLVER OUTDIR SEED...     # md-solver viscosity defaults
#
# LMP is e.g. $LAMMPS_VENV/bin/lmp (`pip install "lammps[mpi]"`); STEPS the measured steps after
# 2000 (nve/limit) + 3000 (equilibration) steps, dt = 0.005, profiles every 200 steps (1 time
# unit). Outputs: OUTDIR/lmp-sSEED.prof (+ .log) or OUTDIR/ours-sSEED.json (+ .err). Analyse
# with bench/viscosity-profile.py --seeds (LAMMPS files: add --g 0.5 --ly 24 --block-time 1
# --drop 10).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
mode=$1 bin=$2 out=$3
shift 3
mkdir -p "$out"
case $mode in
lammps)
    steps=$1
    shift
    for s in "$@"; do
        nice -n 10 "$bin" -in "$here/lammps/in.rp-md" -log "$out/lmp-s$s.log" \
            -var eps 1 -var sig 1 -var rc 2.94 -var gamma 2.5 -var kt 1.8 \
            -var lx 12 -var ly 24 -var lz 8 -var natoms 1382 -var g 0.5 \
            -var equil 3000 -var steps "$steps" -var nblk 200 -var seed "$s" \
            -var out "$out/lmp-s$s.prof" > /dev/null
    done
    ;;
ours)
    for s in "$@"; do
        nice -n 10 "$bin" viscosity --fluid table2 --threads 1 --seed "$s" --json \
            > "$out/ours-s$s.json" 2> "$out/ours-s$s.err"
    done
    ;;
*)
    echo "usage: $0 lammps LMP OUTDIR STEPS SEED... | ours MD_SOLVER OUTDIR SEED..." >&2
    exit 2
    ;;
esac
