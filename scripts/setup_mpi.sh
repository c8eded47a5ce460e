#!/usr/bin/env bash
# Install what the DEM over MPI (dem_mpi/) needs to build and run (idempotent): Debian's OpenMPI
# (mpirun, mpicc and the headers that the `mpi` crate's build probes) and libclang, which the
# crate's bindgen step loads. A second run only checks.
set -euo pipefail
PKGS=(libopenmpi-dev openmpi-bin libclang-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[setup_mpi] ${PKGS[*]} present ($(mpirun --version 2>/dev/null | head -n1))"
  exit 0
fi
echo "[setup_mpi] installing ${missing[*]}"
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
for tool in mpicc mpirun; do
  command -v "$tool" >/dev/null || { echo "[setup_mpi] ERROR: $tool still missing after install" >&2; exit 1; }
done
