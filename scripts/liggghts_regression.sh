#!/usr/bin/env bash
# Regression runs against LIGGGHTS 3.8: installs LIGGGHTS if needed (setup_liggghts.sh), builds
# the harness in release mode and runs it. Writes target/regression/liggghts.csv and prints the
# table; exits non-zero if any row fails.
#   scripts/liggghts_regression.sh [--quick] [other harness options, e.g. --only settle]
# --quick: single contacts, re-contacts and a 500-bead settle (a few minutes on 2 cores); without it the full
# set adds the 3000-bead column, the 100,000-bead throughput bed and the shipped example.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup_liggghts.sh
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target/liggghts-helper}"
cargo build --release --quiet --bin liggghts_regression
exec "$CARGO_TARGET_DIR/release/liggghts_regression" "$@"
