#!/usr/bin/env bash
# Prepare everything the OpenFOAM side of the project needs to build and run.
#
#   scripts/setup_openfoam.sh            # idempotent; a second run only checks
#
# What it does (each step is skipped when its result is already there):
#   1. apt: install Debian's `openfoam` (ESI v1912: binaries in /usr/bin, libraries in
#      /usr/lib) and the build tools (g++, make, dpkg-dev) if missing.
#   2. apt: enable deb-src on the existing Debian entry (adds `deb-src` to its Types,
#      naming no host) so the matching source package can be fetched.
#   3. Fetch the source package of the installed version into target/openfoam-src/
#      (headers and wmake; Debian ships neither) and unpack it there.
#   4. Build the wmake helpers (wmake/src/Allmake) and the lnInclude folders of src/.
#   5. Write target/openfoam/env.sh (build environment: WM_PROJECT_DIR = the source
#      tree, FOAM_USER_APPBIN/LIBBIN = target/openfoam/{bin,lib}) and
#      target/openfoam/run-env.sh (run environment: WM_PROJECT_DIR=/usr/share/openfoam,
#      our bin/lib first on PATH/LD_LIBRARY_PATH). scripts/openfoam_run.sh wraps the latter.
#   6. Build the coupling library's C ABI (cargo build --release -p coupling_c, with the
#      programs jetbed and fluid so the features match the test build) into
#      target/openfoam/lib, then our solver(s) under openfoam_case/ with wmake
#      (incremental; jetbedFoam links -lcoupling_c with an rpath to that folder).
#
# It writes into /usr only through apt, and into /etc only the deb-src switch.
# Facts behind the choices: docs/design.md ("External tools") and docs/openfoam.md.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SRC_PARENT="$ROOT/target/openfoam-src"
OF_OUT="$ROOT/target/openfoam"
SOURCES=/etc/apt/sources.list.d/debian.sources
T0=$(date +%s.%N)

# One setup at a time (tests call this script from parallel threads).
mkdir -p "$ROOT/target"
exec 9>"$ROOT/target/.setup_openfoam.lock"
flock 9

say()  { printf '[setup_openfoam] %s\n' "$*"; }
die()  { printf '[setup_openfoam] ERROR: %s\n' "$*" >&2; exit 1; }
elapsed() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"
    elif command -v sudo >/dev/null 2>&1; then sudo "$@"
    else die "need root (or sudo) for: $*"; fi
}

pkg_installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }

APT_UPDATED=0
apt_update() {
    if [ "$APT_UPDATED" -eq 0 ]; then
        say "apt-get update"
        as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
        APT_UPDATED=1
    fi
}

# ---------------------------------------------------------------- 1. packages
t=$(date +%s.%N)
NEED_PKGS=(openfoam g++ make dpkg-dev)
MISSING=()
for p in "${NEED_PKGS[@]}"; do pkg_installed "$p" || MISSING+=("$p"); done
if [ "${#MISSING[@]}" -gt 0 ]; then
    apt_update
    say "apt-get install ${MISSING[*]}"
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${MISSING[@]}" >/dev/null
    say "installed ${MISSING[*]} ($(elapsed "$t") s)"
else
    say "packages present: ${NEED_PKGS[*]}"
fi
OF_VERSION=$(dpkg-query -W -f='${Version}' openfoam)
OF_SRC_VERSION=$(dpkg-query -W -f='${source:Version}' openfoam)
say "openfoam binary package $OF_VERSION (source $OF_SRC_VERSION)"

# ---------------------------------------------------------------- 2. deb-src
deb_src_enabled() {
    grep -Eq '^Types:.*deb-src' "$SOURCES" 2>/dev/null && return 0
    grep -Eqs '^deb-src ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list && return 0
    return 1
}
if deb_src_enabled; then
    say "deb-src already enabled"
else
    if [ -f "$SOURCES" ]; then
        say "enabling deb-src in $SOURCES (Types: deb -> Types: deb deb-src)"
        as_root sed -i -E 's/^Types:[[:space:]]*deb[[:space:]]*$/Types: deb deb-src/' "$SOURCES"
    elif [ -f /etc/apt/sources.list ] && grep -Eq '^deb ' /etc/apt/sources.list; then
        say "enabling deb-src in /etc/apt/sources.list (one deb-src line per deb line)"
        as_root sed -i -E 's/^deb (.*)$/deb \1\ndeb-src \1/' /etc/apt/sources.list
    else
        die "no Debian apt source found to enable deb-src on ($SOURCES, /etc/apt/sources.list)"
    fi
    deb_src_enabled || die "deb-src still not enabled after editing the apt sources"
    APT_UPDATED=0
fi

# ---------------------------------------------------------------- 3. source package
UPSTREAM_VERSION=${OF_SRC_VERSION%-*}          # 1912.200626
SRC_DIR="$SRC_PARENT/openfoam-$UPSTREAM_VERSION"
if [ -f "$SRC_DIR/.setup-unpacked" ]; then
    say "source tree present: ${SRC_DIR#$ROOT/}"
else
    t=$(date +%s.%N)
    mkdir -p "$SRC_PARENT"
    if ! ls "$SRC_PARENT"/openfoam_"$OF_SRC_VERSION"*.dsc >/dev/null 2>&1; then
        # apt-get source needs the deb-src index; refresh it once if it does not know the package.
        if ! apt-cache showsrc openfoam 2>/dev/null | grep -q "^Version: $OF_SRC_VERSION\$"; then
            APT_UPDATED=0; apt_update
        fi
        say "apt-get source --download-only openfoam=$OF_SRC_VERSION -> ${SRC_PARENT#$ROOT/}"
        (cd "$SRC_PARENT" && apt-get source -qq --download-only "openfoam=$OF_SRC_VERSION" 2>&1 \
            | grep -v 'unsandboxed as root' || true)
    fi
    DSC=$(ls "$SRC_PARENT"/openfoam_"$OF_SRC_VERSION"*.dsc 2>/dev/null | head -n1 || true)
    [ -n "$DSC" ] || die "apt-get source did not produce openfoam_${OF_SRC_VERSION}.dsc in $SRC_PARENT"
    rm -rf "$SRC_DIR"
    say "unpacking $(basename "$DSC") (with Debian's patches, as the binary package was built)"
    dpkg-source --no-check -x "$DSC" "$SRC_DIR" >/dev/null
    touch "$SRC_DIR/.setup-unpacked"
    say "source tree ready ($(elapsed "$t") s)"
fi

# ---------------------------------------------------------------- 5. env files
# (written before step 4 because the wmake helpers are built with it)
mkdir -p "$OF_OUT/bin" "$OF_OUT/lib"
OF_LIBDIR=""
for d in /usr/lib/openfoam/openfoam1912/platforms/linux64GccDPInt32Opt/lib /usr/lib/openfoam/openfoam1912/lib /usr/lib/x86_64-linux-gnu /usr/lib; do
    if [ -e "$d/libfiniteVolume.so" ]; then OF_LIBDIR="$d"; break; fi
done
[ -n "$OF_LIBDIR" ] || OF_LIBDIR=$(dirname "$(find /usr/lib -name libfiniteVolume.so -print -quit 2>/dev/null)")
[ -e "$OF_LIBDIR/libfiniteVolume.so" ] || die "libfiniteVolume.so not found under /usr/lib; is openfoam installed?"

ENV_NEW=$(cat <<ENVEOF
# Generated by scripts/setup_openfoam.sh; source it to BUILD OpenFOAM code with wmake.
# To RUN OpenFOAM binaries use run-env.sh (or scripts/openfoam_run.sh) instead.
export OPENFOAM_PROJECT_ROOT="$ROOT"
export WM_PROJECT=OpenFOAM
export WM_PROJECT_VERSION=v1912
export WM_PROJECT_DIR="$SRC_DIR"
export WM_DIR="\$WM_PROJECT_DIR/wmake"
export WM_ARCH=linux64
export WM_ARCH_OPTION=64
export WM_COMPILER=Gcc
export WM_COMPILER_TYPE=system
export WM_PRECISION_OPTION=DP
export WM_LABEL_SIZE=32
export WM_LABEL_OPTION=Int32
export WM_COMPILE_OPTION=Opt
export WM_MPLIB=SYSTEMOPENMPI
export WM_OPTIONS=linux64GccDPInt32Opt
export WM_COMPILER_LIB_ARCH=64
export WM_CC=gcc
export WM_CXX=g++
export WM_CFLAGS="-m64 -fPIC"
export WM_CXXFLAGS="-m64 -fPIC -std=c++11"
export WM_LDFLAGS="-m64"
export FOAM_SRC="\$WM_PROJECT_DIR/src"
export FOAM_ETC="\$WM_PROJECT_DIR/etc"
export FOAM_MPI=openmpi-system
# Debian's libraries (what our code links against); never written to.
export OPENFOAM_SYSTEM_LIBDIR="$OF_LIBDIR"
# Every build output goes to the project's build tree, never /usr.
export FOAM_APPBIN="$OF_OUT/bin"
export FOAM_LIBBIN="$OF_OUT/lib"
export FOAM_USER_APPBIN="$OF_OUT/bin"
export FOAM_USER_LIBBIN="$OF_OUT/lib"
export FOAM_SITE_APPBIN="$OF_OUT/bin"
export FOAM_SITE_LIBBIN="$OF_OUT/lib"
export FOAM_EXT_LIBBIN="$OF_OUT/lib"
export PATH="\$WM_DIR:\$PATH"
ENVEOF
)
RUNENV_NEW=$(cat <<ENVEOF
# Generated by scripts/setup_openfoam.sh; source it to RUN OpenFOAM binaries (Debian's and ours).
# Debian's etc/bashrc is broken: do not source it; WM_PROJECT_DIR is all the binaries need.
export OPENFOAM_PROJECT_ROOT="$ROOT"
export WM_PROJECT_DIR=/usr/share/openfoam
export FOAM_USER_APPBIN="$OF_OUT/bin"
export FOAM_USER_LIBBIN="$OF_OUT/lib"
case ":\$PATH:" in *":$OF_OUT/bin:"*) ;; *) export PATH="$OF_OUT/bin:\$PATH";; esac
case ":\${LD_LIBRARY_PATH:-}:" in *":$OF_OUT/lib:"*) ;; *) export LD_LIBRARY_PATH="$OF_OUT/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}";; esac
# MPI ranks need WM_PROJECT_DIR too: mpirun --allow-run-as-root -x WM_PROJECT_DIR -x LD_LIBRARY_PATH -np N solver -parallel
ENVEOF
)
write_if_changed() {  # file content
    if [ -f "$1" ] && [ "$(cat "$1")" = "$2" ]; then say "unchanged: ${1#$ROOT/}"
    else printf '%s\n' "$2" > "$1"; say "wrote ${1#$ROOT/}"; fi
}
write_if_changed "$OF_OUT/env.sh" "$ENV_NEW"
write_if_changed "$OF_OUT/run-env.sh" "$RUNENV_NEW"

# ---------------------------------------------------------------- 4. wmake helpers, lnInclude
# shellcheck disable=SC1091
source "$OF_OUT/env.sh"
HELPER_DIR="$WM_PROJECT_DIR/platforms/tools/$WM_ARCH$WM_COMPILER"
if [ -x "$HELPER_DIR/wmkdepend" ] && [ -x "$HELPER_DIR/lemon" ]; then
    say "wmake helpers present"
else
    t=$(date +%s.%N)
    say "building wmake helpers (wmake/src/Allmake)"
    (cd "$WM_DIR/src" && ./Allmake >"$OF_OUT/wmake-helpers.log" 2>&1) \
        || die "wmake helpers failed; see ${OF_OUT#$ROOT/}/wmake-helpers.log"
    [ -x "$HELPER_DIR/wmkdepend" ] || die "wmake helpers built but $HELPER_DIR/wmkdepend is missing"
    say "wmake helpers built ($(elapsed "$t") s)"
fi
if [ -f "$SRC_DIR/.setup-lninclude" ]; then
    say "lnInclude folders present"
else
    t=$(date +%s.%N)
    say "creating lnInclude folders (wmakeLnIncludeAll src)"
    (cd "$FOAM_SRC" && wmakeLnIncludeAll . >"$OF_OUT/lninclude.log" 2>&1) \
        || die "wmakeLnIncludeAll failed; see ${OF_OUT#$ROOT/}/lninclude.log"
    [ -f "$FOAM_SRC/finiteVolume/lnInclude/fvCFD.H" ] || die "lnInclude incomplete: finiteVolume/lnInclude/fvCFD.H missing"
    touch "$SRC_DIR/.setup-lninclude"
    say "lnInclude ready ($(elapsed "$t") s)"
fi

# ---------------------------------------------------------------- 5b. coupling library
# The C ABI (coupling/c_abi/include/coupling.h) our solver links against: libcoupling_c.so, built by
# cargo from the workspace's Cargo.lock (the same one the DEM side uses), into target/release
# whatever CARGO_TARGET_DIR says, then copied to target/openfoam/lib (what the solver's
# Make/options link against and its rpath names) when it changed.
t=$(date +%s.%N)
command -v cargo >/dev/null 2>&1 || die "cargo not found (needed to build the coupling library)"
# It is built together with the two programs (jetbed, fluid_native): cargo resolves the features
# of the dependencies over the packages it is asked for, and alone coupling_c would select other
# features of iceoryx2's dependencies (toml, winnow, serde_core, syn) than the programs and the
# tests do, so a fresh machine would build iceoryx2 and the coupling library twice (~2 min).
# With the programs beside it, the test build and the launcher's build find all of it done.
(cd "$ROOT" && cargo build --release -q -p coupling_c -p jetbed -p fluid --target-dir "$ROOT/target" >"$OF_OUT/build-coupling.log" 2>&1) \
    || { tail -n 30 "$OF_OUT/build-coupling.log" >&2; die "building the coupling library failed; see ${OF_OUT#$ROOT/}/build-coupling.log"; }
CPL_SO="$ROOT/target/release/libcoupling_c.so"
[ -f "$CPL_SO" ] || die "cargo built the coupling_c package but $CPL_SO is missing"
if cmp -s "$CPL_SO" "$OF_OUT/lib/libcoupling_c.so"; then
    say "coupling library up to date: ${OF_OUT#$ROOT/}/lib/libcoupling_c.so ($(elapsed "$t") s)"
else
    cp -f "$CPL_SO" "$OF_OUT/lib/libcoupling_c.so.tmp" && mv -f "$OF_OUT/lib/libcoupling_c.so.tmp" "$OF_OUT/lib/libcoupling_c.so"
    say "coupling library -> ${OF_OUT#$ROOT/}/lib/libcoupling_c.so ($(elapsed "$t") s)"
fi
export JETBED_COUPLING_INC="$ROOT/coupling/c_abi/include"
export JETBED_COUPLING_LIB="$OF_OUT/lib"

# ---------------------------------------------------------------- 6. our code
for app in "$ROOT"/openfoam_case/utilities/*/ "$ROOT"/openfoam_case/solver/*/; do
    [ -f "$app/Make/files" ] || continue
    name=$(basename "$app")
    t=$(date +%s.%N)
    log="$OF_OUT/build-$name.log"
    # A failed incremental build (e.g. dependency files naming a header that moved) is retried
    # once from clean objects.
    if (cd "$app" && wmake >"$log" 2>&1) \
        || { say "incremental build of $name failed; wclean and one clean build"; \
             (cd "$app" && wclean >>"$log" 2>&1 && wmake >>"$log" 2>&1); }; then
        say "built $name -> ${FOAM_USER_APPBIN#$ROOT/}/$name ($(elapsed "$t") s; log ${log#$ROOT/})"
    else
        tail -n 30 "$log" >&2
        die "building $name failed; see ${log#$ROOT/}"
    fi
done

say "done in $(elapsed "$T0") s. Build env: ${OF_OUT#$ROOT/}/env.sh; run env: ${OF_OUT#$ROOT/}/run-env.sh (or scripts/openfoam_run.sh CMD ...)"
