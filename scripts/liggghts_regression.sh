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
# The harness is built in the same target folder as everything else (CARGO_TARGET_DIR if set), so
# after `cargo test --workspace --release` this build is a no-op instead of a second full build.
target="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --release --quiet --bin liggghts_regression
exec "$target/release/liggghts_regression" "$@"
