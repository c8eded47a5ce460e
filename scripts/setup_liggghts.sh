#!/usr/bin/env bash
# Installs Debian's LIGGGHTS 3.8 (`liggghts`) and its documentation and examples (`liggghts-doc`)
# if they are missing, and prints the installed versions. Idempotent: a second run installs
# nothing and only prints the versions.
set -euo pipefail

pkgs=(liggghts liggghts-doc)
missing=()
for p in "${pkgs[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if ((${#missing[@]})); then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    echo "setup_liggghts: installing ${missing[*]}"
    # apt-get update only when the package lists do not know the packages yet.
    if ! apt-cache show liggghts >/dev/null 2>&1 || ! apt-cache show liggghts-doc >/dev/null 2>&1; then
        $SUDO apt-get update -q
    fi
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" \
        || { $SUDO apt-get update -q &&
             DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"; }
fi

for p in "${pkgs[@]}"; do
    echo "$p $(dpkg-query -W -f='${Version}' "$p")"
done
command -v liggghts >/dev/null || { echo "setup_liggghts: liggghts not on PATH" >&2; exit 1; }
command -v mpirun >/dev/null || { echo "setup_liggghts: mpirun not on PATH" >&2; exit 1; }
echo "liggghts: $(command -v liggghts)"
