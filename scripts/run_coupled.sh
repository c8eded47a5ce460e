#!/usr/bin/env bash
# Run a coupled CFD-DEM scene: builds the two programs, then hands over to the launcher
# `jetbed couple` (src/couple.rs), which starts the DEM side and the fluid side joined by the
# coupling channels of run NAME (the scene's name).
#
#   scripts/run_coupled.sh SCENE.toml [--fluid native|openfoam] [--np N] [--ranks R] [--threads T] [--steps K] [--force]
#
# Outputs go under target/runs/NAME/: dem/ (particle VTK, time series, checkpoints), fluid/
# (fields, monitors/*.csv, checkpoints), dem.log, fluid.log, summary.txt (the report) and
# overview.png (pressure drop against time, beads seen from the front). A finished run is not
# re-run unless --force is given (exit 3). If either side fails, the other is stopped and the
# launcher says which side failed, how (exit code or signal) and the tail of both logs (exit 1).
# An interrupted run (Ctrl-C, kill, crash; exit 130) is resumed by the same command from the
# latest fluid step both sides have a checkpoint of; --force always starts fresh. --steps K
# stops after the first K fluid steps, as run NAME_stepsK in its own folder, from the start.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
echo "== building (release)"
scripts/setup_plotting.sh > /dev/null  # the report's figure font (idempotent)
cargo build --release -q -p jetbed --bin jetbed -p fluid --bin fluid_native
# several DEM ranks (--ranks R > 1): the MPI DEM side too (OpenMPI from setup_mpi.sh)
prev=""
for arg in "$@"; do
    if [[ "$prev" == "--ranks" && "$arg" != "1" ]] || [[ "$arg" == --ranks=* && "$arg" != "--ranks=1" ]]; then
        scripts/setup_mpi.sh > /dev/null
        cargo build --release -q -p dem_mpi --bin dem_mpi_coupled
    fi
    prev="$arg"
done
exec target/release/jetbed couple "$@"
