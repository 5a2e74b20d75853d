#!/bin/sh
# Wrapper: see bench/compare-lammps.py --help. LAMMPS venv: --venv PATH or $LAMMPS_VENV
# (default .venv-lammps in the repository).
exec python3 "$(dirname "$0")/compare-lammps.py" "$@"
