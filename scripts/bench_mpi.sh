#!/usr/bin/env bash
# The DEM on 2 MPI ranks against 1 rank in one run (docs/performance.md, "The DEM on MPI ranks"):
# builds dem_mpi, then times the same steps of a scene (default: the dense hcp bed of 100,000
# beads, scenes/regression/dense_bed.toml) on 1 rank with 2 threads, 1 rank with 1 thread, and
# 2 ranks with 1 thread each, and prints each run's particle-steps/s and bytes sent per step.
# Usage: scripts/bench_mpi.sh [SCENE] [STEPS]
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:-scenes/regression/dense_bed.toml}
STEPS=${2:-200}
scripts/setup_mpi.sh >/dev/null
cargo build --release -q -p dem_mpi
BIN=target/release/dem_mpi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
run() {
  local label=$1
  shift
  echo "== $label"
  "$@" | grep -E "^(particle_steps_per_s|wall_s|bytes_per_step|ghost_bytes_per_step|migrant_bytes_per_step|message_s_min_max|migrants|redistributions|axis|cuts) "
}
run "1 rank, 2 threads" env RAYON_NUM_THREADS=2 "$BIN" "$SCENE" --steps "$STEPS"
run "1 rank, 1 thread" env RAYON_NUM_THREADS=1 "$BIN" "$SCENE" --steps "$STEPS"
run "2 ranks, 1 thread each" mpirun --oversubscribe -np 2 -x RAYON_NUM_THREADS=1 "$BIN" "$SCENE" --steps "$STEPS"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
