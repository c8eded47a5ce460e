#!/usr/bin/env bash
# The project's test command (README.md "Run the tests"; .ci/run calls exactly this).
# Installs what the tests need (idempotent), then runs every test with the optimized test profile.
set -euo pipefail
cd "$(dirname "$0")/.."
for setup in scripts/setup_openfoam.sh scripts/setup_liggghts.sh scripts/setup_plotting.sh scripts/setup_mpi.sh; do
  if [ -x "$setup" ]; then
    echo "== $setup"
    "$setup"
  fi
done
echo "== cargo test --workspace --release"
cargo test --workspace --release
