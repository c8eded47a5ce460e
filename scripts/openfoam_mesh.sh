#!/usr/bin/env bash
# Mesh a case written by openfoam_case/generate_case.py:
#   scripts/openfoam_mesh.sh CASE_DIR [NP]
# box: blockMesh. jet_bed: blockMesh, (EB) surfaceFeatureExtract, snappyHexMesh (serial, or
# NP MPI ranks: decomposePar / mpirun / reconstructParMesh), topoSet (pressure-tap zone, flow-jet
# face sets), createPatch (jet inflow patches), then 0.orig -> 0 and checkMesh.
# Each step's wall time and peak resident memory go to CASE_DIR/mesh_stats.txt (key = value)
# and its log to CASE_DIR/log.<step>. Fails (non-zero) if any step or checkMesh fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CASE="${1:?usage: openfoam_mesh.sh CASE_DIR [NP]}"
NP="${2:-1}"
[ -f "$CASE/case.json" ] || { echo "openfoam_mesh: $CASE/case.json missing: not a generated case" >&2; exit 2; }
CASE="$(cd "$CASE" && pwd)"
RUN="$ROOT/scripts/openfoam_run.sh"
KIND=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["kind"])' "$CASE/case.json")
JETS=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["jet_model"])' "$CASE/case.json")
STATS="$CASE/mesh_stats.txt"
: > "$STATS"
cd "$CASE"
rm -rf constant/polyMesh processor* 0 postProcessing

step() {  # name command...
    local name=$1; shift
    local t0 t1
    t0=$(date +%s.%N)
    if ! /usr/bin/time -f '%M' -o "log.$name.mem" "$RUN" "$@" > "log.$name" 2>&1; then
        echo "openfoam_mesh: $name failed; last lines of $CASE/log.$name:" >&2
        tail -n 25 "log.$name" >&2
        exit 1
    fi
    t1=$(date +%s.%N)
    local kb; kb=$(tail -n1 "log.$name.mem")
    awk -v n="$name" -v a="$t0" -v b="$t1" -v kb="$kb" 'BEGIN{printf "%s_wall_s = %.2f\n%s_peak_rss_mib = %.1f\n", n, b-a, n, kb/1024}' >> "$STATS"
    printf 'openfoam_mesh: %-22s %6.1f s  (peak RSS of one process %s MiB)\n' "$name" \
        "$(awk -v a="$t0" -v b="$t1" 'BEGIN{print b-a}')" "$((kb / 1024))"
}

step blockMesh blockMesh -case "$CASE"
if [ "$KIND" = jet_bed ]; then
    [ "$JETS" = EB ] && step surfaceFeatureExtract surfaceFeatureExtract -case "$CASE"
    if [ "$NP" -gt 1 ]; then
        sed -i -E "s/^numberOfSubdomains .*/numberOfSubdomains $NP;/; s/^coeffs .*/coeffs          { n (1 $NP 1); }/" system/decomposeParDict
        step decomposePar decomposePar -case "$CASE" -force
        step snappyHexMesh mpirun -np "$NP" snappyHexMesh -case "$CASE" -parallel -overwrite
        step reconstructParMesh reconstructParMesh -case "$CASE" -constant
        rm -rf processor*
    else
        step snappyHexMesh snappyHexMesh -case "$CASE" -overwrite
    fi
    step topoSet topoSet -case "$CASE"
    [ "$JETS" != none ] && step createPatch createPatch -case "$CASE" -overwrite
fi
cp -r 0.orig 0
step checkMesh checkMesh -case "$CASE"
grep -q "Mesh OK." log.checkMesh || { echo "openfoam_mesh: checkMesh did not report 'Mesh OK.' (see $CASE/log.checkMesh)" >&2; exit 1; }
echo "openfoam_mesh: done; stats in $STATS"
