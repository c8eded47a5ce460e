#!/usr/bin/env bash
# Run a coupled CFD-DEM scene: the DEM side (`jetbed run --couple`) and a fluid side, joined
# by the coupling channels of run NAME (the scene's name).
#
#   scripts/run_coupled.sh SCENE.toml [--fluid native|openfoam] [--np N] [--threads T] [--steps K] [--force]
#
# Outputs go under target/runs/NAME/: dem/ (particle VTK, time series, checkpoint),
# fluid/ (fields, monitors/*.csv, checkpoints), dem.log, fluid.log, summary.txt (the report,
# `jetbed report run`) and overview.png (pressure drop against time, beads seen from the front).
# A finished run is not re-run unless --force is given. If either side fails, the other is
# stopped and the script says which side failed, why (the tail of its log), and exits non-zero.
# An interrupted run (the folder exists without summary.txt: Ctrl-C, kill, crash) is resumed
# from the latest fluid step K both sides have a checkpoint of (scripts/coupled_resume.py):
# the DEM side from dem/checkpoints/step_K.bin, the fluid side from its step-K checkpoint
# (native: fluid/checkpoint/step_K.bin; OpenFOAM: the time folder of step K); with nothing to
# resume from it starts fresh, and --force always starts fresh.
# --steps K stops after the first K fluid steps (either fluid side; OpenFOAM: the case's
# couplingProperties maxSteps), as run NAME_stepsK in its own folder, always from the start: a
# benchmark of the scene's start (e.g. the full-scale jet bed).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

usage() { echo "usage: scripts/run_coupled.sh SCENE.toml [--fluid native|openfoam] [--np N] [--threads T] [--steps K] [--force]" >&2; exit 2; }
[ $# -ge 1 ] || usage
SCENE="$1"; shift
FLUID=native; NP=1; THREADS=""; FORCE=0; STEPS=""
while [ $# -gt 0 ]; do
  case "$1" in
    --fluid) FLUID="${2:-}"; shift 2 ;;
    --np) NP="${2:-}"; shift 2 ;;
    --threads) THREADS="${2:-}"; shift 2 ;;
    --steps) STEPS="${2:-}"; shift 2 ;;
    --force) FORCE=1; shift ;;
    *) usage ;;
  esac
done
[ -f "$SCENE" ] || { echo "run_coupled: scene file $SCENE not found" >&2; exit 2; }
case "$FLUID" in native|openfoam) ;; *) echo "run_coupled: --fluid must be native or openfoam, got '$FLUID'" >&2; exit 2 ;; esac
NAME="$(python3 -c 'import sys,tomllib; print(tomllib.load(open(sys.argv[1],"rb"))["name"])' "$SCENE")"
# The run folder and the channels' service names come from the name: check it before anything
# is built, started or removed (the same rule as both sides' --run; no '/', '.' or spaces).
[[ "$NAME" =~ ^[A-Za-z0-9_-]{1,64}$ ]] || { echo "run_coupled: scene name '$NAME' in $SCENE is not allowed: use 1-64 letters, digits, '_' or '-'" >&2; exit 2; }
if [ -n "$STEPS" ]; then
  [[ "$STEPS" =~ ^[1-9][0-9]*$ ]] || { echo "run_coupled: --steps must be a whole number >= 1, got '$STEPS'" >&2; exit 2; }
  NAME="${NAME}_steps${STEPS}"
  FORCE=1  # a benchmark run: always from the start
fi
RUN_DIR="target/runs/$NAME"
if [ -f "$RUN_DIR/summary.txt" ] && [ "$FORCE" -eq 0 ]; then
  echo "run_coupled: $RUN_DIR is a finished run (summary.txt exists); use --force to run it again" >&2
  exit 3
fi
RESUME_K=""; RESUME_T=""; RESUME_REF=""
if [ -d "$RUN_DIR" ] && [ "$FORCE" -eq 0 ]; then
  # An interrupted run: resume it with the options it was started with.
  if [ -f "$RUN_DIR/run.conf" ] && [ "$(cat "$RUN_DIR/run.conf")" != "fluid=$FLUID np=$NP" ]; then
    echo "run_coupled: $RUN_DIR is an interrupted run started with '$(cat "$RUN_DIR/run.conf")', not 'fluid=$FLUID np=$NP': give the same --fluid/--np to resume it, or --force to start over" >&2
    exit 2
  fi
  if found=$(python3 scripts/coupled_resume.py find "$RUN_DIR" "$FLUID" 2>"$RUN_DIR/resume_why.txt"); then
    read -r RESUME_K RESUME_T RESUME_REF <<<"$found"
    echo "== resuming run $NAME from fluid step $RESUME_K, t = $RESUME_T s (interrupted run in $RUN_DIR; --force starts over)"
    python3 scripts/coupled_resume.py prune "$RUN_DIR" "$FLUID" "$RESUME_K"
  else
    echo "== run $NAME: $RUN_DIR holds an interrupted run with nothing to resume from ($(cat "$RUN_DIR/resume_why.txt")); starting fresh"
  fi
fi
if [ -z "$RESUME_K" ]; then
  rm -rf "$RUN_DIR"; mkdir -p "$RUN_DIR"
else
  # Keep the interrupted attempt's logs.
  for side in dem fluid; do
    if [ -f "$RUN_DIR/$side.log" ]; then mv "$RUN_DIR/$side.log" "$RUN_DIR/$side.log.before_step_$RESUME_K"; fi
  done
fi
echo "fluid=$FLUID np=$NP" > "$RUN_DIR/run.conf"

echo "== building (release)"
scripts/setup_plotting.sh > /dev/null  # the report's figure font (idempotent)
cargo build --release -q -p jetbed --bin jetbed
FLUID_CMD=()
case "$FLUID" in
  native)
    cargo build --release -q -p fluid --bin fluid_native
    FLUID_CMD=(target/release/fluid_native "$SCENE" --out "$RUN_DIR/fluid" --run "$NAME")
    if [ -n "$RESUME_K" ]; then FLUID_CMD+=(--resume "$RESUME_REF"); fi
    if [ -n "$STEPS" ]; then FLUID_CMD+=(--steps "$STEPS"); fi
    ;;
  openfoam)
    # Setup (idempotent: libcoupling + jetbedFoam), the case from the scene's [fluid] with
    # `exchange coupled` for run NAME, the mesh (before the DEM side starts, so meshing time
    # does not count against the handshake's connect timeout), then Allrun runs the solver
    # (decomposePar and mpirun with --np N > 1), forwards TERM to it and converts the monitors
    # to fluid/monitors/*.csv (p is in Pa: the solver's pressure is not kinematic).
    scripts/setup_openfoam.sh > "$RUN_DIR/setup_openfoam.log" 2>&1 \
      || { tail -n 20 "$RUN_DIR/setup_openfoam.log" >&2; echo "run_coupled: scripts/setup_openfoam.sh failed (log $RUN_DIR/setup_openfoam.log)" >&2; exit 1; }
    if [ -z "$RESUME_K" ]; then
      python3 openfoam_case/generate_case.py "$SCENE" "$RUN_DIR/fluid" --np "$NP" --coupled "$NAME" --max-steps "${STEPS:-0}"
      scripts/openfoam_mesh.sh "$RUN_DIR/fluid" "$NP" > "$RUN_DIR/mesh.log" 2>&1 \
        || { tail -n 20 "$RUN_DIR/mesh.log" >&2; echo "run_coupled: meshing failed (log $RUN_DIR/mesh.log)" >&2; exit 1; }
      FLUID_CMD=("$RUN_DIR/fluid/Allrun")
    else
      # The case and mesh (and decomposition) of the interrupted run; start at step K's time.
      FLUID_CMD=("$RUN_DIR/fluid/Allrun" --resume "$RESUME_REF")
    fi
    ;;
esac
DEM_CMD=(target/release/jetbed run "$SCENE" --couple "$NAME" --quiet --output "$RUN_DIR/dem")
[ -n "$THREADS" ] && DEM_CMD+=(--threads "$THREADS")
if [ -n "$RESUME_K" ]; then
  DEM_CMD+=(--resume "$RUN_DIR/dem/checkpoints/step_$(printf %09d "$RESUME_K").bin")
fi

echo "== run $NAME: fluid side $FLUID, outputs in $RUN_DIR"
# An error exit prints its message, not a backtrace (panics keep theirs with RUST_BACKTRACE):
# the failure report below shows each side's last log lines.
export RUST_LIB_BACKTRACE=0
T0=$(date +%s.%N)
"${FLUID_CMD[@]}" > "$RUN_DIR/fluid.log" 2>&1 &
FLUID_PID=$!
"${DEM_CMD[@]}" > "$RUN_DIR/dem.log" 2>&1 &
DEM_PID=$!
INTERRUPTED=0
trap 'INTERRUPTED=1; kill $FLUID_PID $DEM_PID 2>/dev/null || true' INT TERM

# Progress: the DEM side's coupling.csv grows one row per fluid step.
status_of() { kill -0 "$1" 2>/dev/null && echo running || echo done; }
shown=""
while [ "$(status_of $FLUID_PID)" = running ] && [ "$(status_of $DEM_PID)" = running ]; do
  sleep 5 || true  # a signal to the process group also ends the sleep
  if [ -f "$RUN_DIR/dem/coupling.csv" ]; then
    last=$(tail -n 2 "$RUN_DIR/dem/coupling.csv" | head -n 1 | awk -F, '$1 ~ /^[0-9]+$/ {printf "fluid step %s, t = %.6g s", $1, $2}')
    [ -n "$last" ] && [ "$last" != "$shown" ] && echo "   $last" && shown="$last"
  fi
done
set +e
if [ "$(status_of $DEM_PID)" = done ]; then
  wait $DEM_PID; DEM_RC=$?; FIRST=dem
else
  wait $FLUID_PID; FLUID_RC=$?; FIRST=fluid
fi
# After a failure, give the other side the protocol's liveness window (5 s) to notice, then stop
# it. After a clean end the other side has been told (shutdown) and is writing its final outputs
# (a full-scale bed's checkpoint and VTK take a while): wait for it, up to 10 minutes.
if [ "${DEM_RC:-${FLUID_RC:-1}}" -eq 0 ]; then GRACE=1200; else GRACE=20; fi
for i in $(seq 1 "$GRACE"); do
  [ "$(status_of $FLUID_PID)" = done ] && [ "$(status_of $DEM_PID)" = done ] && break
  [ "$i" -eq 20 ] && [ "$GRACE" -gt 20 ] && echo "   the $FIRST side has finished; waiting for the other to write its final outputs"
  sleep 0.5
done
kill $FLUID_PID $DEM_PID 2>/dev/null
wait $DEM_PID 2>/dev/null; DEM_RC=${DEM_RC:-$?}
wait $FLUID_PID 2>/dev/null; FLUID_RC=${FLUID_RC:-$?}
set -e
WALL=$(python3 -c "import time,sys; print(f'{time.time()-float(sys.argv[1]):.1f}')" "$T0")
if [ "$INTERRUPTED" -eq 1 ]; then
  echo "run_coupled: run $NAME interrupted after $WALL s (dem exit $DEM_RC, fluid exit $FLUID_RC); run the same command again to resume it from the last checkpoint both sides have, or with --force to start over" >&2
  exit 130
fi
if [ "$DEM_RC" -ne 0 ] || [ "$FLUID_RC" -ne 0 ]; then
  echo "run_coupled: run $NAME FAILED after $WALL s (first to stop: $FIRST side; dem exit $DEM_RC, fluid exit $FLUID_RC)" >&2
  for side in $FIRST dem fluid; do
    echo "---- last lines of $RUN_DIR/$side.log" >&2
    tail -n 15 "$RUN_DIR/$side.log" >&2
  done | awk '!seen[$0]++' >&2
  exit 1
fi
target/release/jetbed report run "$RUN_DIR" --scene "$SCENE" --fluid "$FLUID" --wall-s "$WALL" > "$RUN_DIR/summary.part"
mv "$RUN_DIR/summary.part" "$RUN_DIR/summary.txt"
cat "$RUN_DIR/summary.txt"
echo "results: $RUN_DIR (summary.txt, overview.png, dem/, fluid/)"
