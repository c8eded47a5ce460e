#!/usr/bin/env bash
# Strong scaling of the DEM over MPI ranks against LIGGGHTS 3.8 in one run (docs/performance.md,
# "The DEM on MPI ranks"): installs OpenMPI and LIGGGHTS if needed, builds jetbed and dem_mpi,
# then runs `jetbed bench mpi` (the dense hcp 100k bed, 1 and 2 ranks of one thread in both
# engines, our bytes per step, and the full jet bed's projection at 64, 512 and 1392 ranks).
# Usage: scripts/bench_mpi.sh [jetbed bench mpi options, e.g. --steps 500]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup_mpi.sh >/dev/null
scripts/setup_liggghts.sh >/dev/null
cargo build --release -q -p dem_mpi --bin dem_mpi -p jetbed --bin jetbed
exec target/release/jetbed bench mpi "$@"
