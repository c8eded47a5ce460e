#!/usr/bin/env bash
# The paper's jet into still gas against the turbulent round free jet (docs/jets.md): builds
# fluid_jet and runs it at 2 x 2, 4 x 4 and 8 x 8 cells across the 3.42 mm window (the paper's
# jet is 2 x 2 cells of 1.71 mm), each printing the comparison (core length, fitted B and x0,
# spreading, RMS against Panchapakesan & Lumley 1993 and Hussein, Capp & George 1994) and
# writing OUT/jet_NxN.csv, then the figure OUT/centreline.png (jet_figure, metrics crate).
# Domains and averaging windows as measured in docs/jets.md (the finer grids on shorter
# domains to fit a 2-core machine); about 10 minutes in all there.
# Usage: scripts/jet_reference.sh [OUT] [RESOLUTIONS...]   (default OUT=target/jet, 2 4 8)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/jet}
shift || true
RES=("$@")
[ ${#RES[@]} -gt 0 ] || RES=(2 4 8)
cargo build --release -q -p fluid --bin fluid_jet
cargo build --release -q -p metrics --bin jet_figure
BIN=target/release/fluid_jet
for n in "${RES[@]}"; do
  case $n in
    2) args=(--length-d 20 --half-width-d 5 --t-start 4e-3 --t-end 12e-3) ;;
    4) args=(--length-d 12 --half-width-d 3 --t-start 1.5e-3 --t-end 4e-3) ;;
    8) args=(--length-d 8 --half-width-d 2 --t-start 0.8e-3 --t-end 2e-3) ;;
    *) echo "jet_reference: resolution $n not set up (2, 4 or 8)" >&2; exit 2 ;;
  esac
  echo "== $n x $n cells across the jet"
  nice -n 10 "$BIN" --cells-across "$n" "${args[@]}" --out "$OUT"
done
csvs=()
for n in "${RES[@]}"; do csvs+=("$OUT/jet_${n}x${n}.csv"); done
target/release/jet_figure "$OUT/centreline.png" "${csvs[@]}"
