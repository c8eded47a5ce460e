#!/usr/bin/env bash
# The paper's jet window at a laminar Reynolds number against Schlichting's round laminar jet
# (docs/jets.md, "A laminar jet"): Re = 50 at 2 x 2 and 4 x 4 cells across the window on a
# 12 D x 8 D x 8 D box, and Re = 100 at 2 x 2 on a 30 D box, each printing the comparison with
# the window's momentum flux and with the flux the jet carries over the fit range, and writing
# OUT/re50/jet_NxN.csv and OUT/re100/jet_2x2.csv. About 10 minutes on 2 shared cores.
# Usage: scripts/jet_laminar.sh [OUT]   (default OUT=target/jet_laminar)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-target/jet_laminar}
cargo build --release -q -p fluid --bin fluid_jet
BIN=target/release/fluid_jet
for n in 2 4; do
  echo "== Re 50, $n x $n cells across the jet"
  nice -n 10 "$BIN" --cells-across "$n" --reynolds 50 --length-d 12 --half-width-d 4 \
    --t-start 1.2 --t-end 2 --fit 5,10 --out "$OUT/re50"
done
echo "== Re 100, 2 x 2 cells across the jet"
nice -n 10 "$BIN" --cells-across 2 --reynolds 100 --length-d 30 --half-width-d 4 \
  --t-start 1.5 --t-end 2.5 --fit 12,24 --out "$OUT/re100"
