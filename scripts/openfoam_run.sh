#!/usr/bin/env bash
# Run an OpenFOAM command (Debian's or ours) in the project's run environment:
#   scripts/openfoam_run.sh blockMesh -case some/case
#   scripts/openfoam_run.sh mpirun -np 2 snappyHexMesh -parallel -overwrite -case some/case
# `mpirun` is given --allow-run-as-root (when root), --oversubscribe (more processors than cores
# may start, as the DEM side's mpirun allows: a grid of 4 boxes on a 2-core machine) and
# -x WM_PROJECT_DIR -x LD_LIBRARY_PATH -x PATH.
# Needs scripts/setup_openfoam.sh to have run (it writes target/openfoam/run-env.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ENV="$ROOT/target/openfoam/run-env.sh"
[ -f "$ENV" ] || { echo "openfoam_run: $ENV missing; run scripts/setup_openfoam.sh first" >&2; exit 2; }
# shellcheck disable=SC1090
source "$ENV"
[ $# -ge 1 ] || { echo "usage: openfoam_run.sh COMMAND [ARGS...]" >&2; exit 2; }
if [ "$1" = mpirun ]; then
    shift
    extra=(--oversubscribe -x WM_PROJECT_DIR -x LD_LIBRARY_PATH -x PATH)
    [ "$(id -u)" -eq 0 ] && extra=(--allow-run-as-root "${extra[@]}")
    exec mpirun "${extra[@]}" "$@"
fi
exec "$@"
