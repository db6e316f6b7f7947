#!/usr/bin/env bash
# MTFluoroNav set-up, build and run, on Debian 12.
#
#   ./build.sh demo    install missing Debian packages, build, run the demo (out/demo)
#   ./build.sh test    install missing Debian packages, build, run all tests (ctest)
#   ./build.sh build   install missing packages and build only
#
# Idempotent: packages already present are skipped, the build is incremental.
# Environment: BUILD_DIR (default build), JOBS (default: all cores), DEMO_OUT (default out/demo).
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
JOBS=${JOBS:-$(nproc)}
mode=${1:-}

case "$mode" in
  demo|test|build) ;;
  *) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 1 ;;
esac

install_packages() {
  local wanted missing=()
  mapfile -t wanted < <(grep -v '^\s*#' Utilities/debian-packages.txt | sed '/^\s*$/d')
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "== installing Debian packages: ${missing[*]}"
  local sudo=
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "need root (or sudo) to install: ${missing[*]}" >&2; exit 2; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# Slicer 5.2.2's MRMLCore built standalone, for the MRML node tests (about 13 min on 2 cores
# the first time, cached outside the clone, seconds afterwards). Prints its folder, or nothing
# when it cannot be had (the node tests then report themselves skipped). MTFN_MRML=OFF skips it.
mrml_standalone_dir() {
  [ "${MTFN_MRML:-ON}" = OFF ] && return 0
  mkdir -p "$BUILD_DIR"
  local log="$BUILD_DIR/mrml-standalone.log" out
  echo "== MRMLCoreStandalone (log: $log)" >&2
  if out=$("$ROOT/Utilities/MRMLCoreStandalone/build.sh" 2>"$log"); then
    sed -n 's/^MRMLCoreStandalone_DIR=//p' <<<"$out" | tail -1
  else
    echo "   not available, the MRML node tests will be skipped: $(tail -1 "$log")" >&2
  fi
}

configure_and_build() {
  local mrml
  mrml=$(mrml_standalone_dir)
  if [ ! -f "$BUILD_DIR/CMakeCache.txt" ] ||
     { [ -n "$mrml" ] && ! grep -q "^MRMLCoreStandalone_DIR:[A-Z]*=$mrml\$" "$BUILD_DIR/CMakeCache.txt"; }; then
    echo "== configuring in $BUILD_DIR"
    cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${mrml:+-DMRMLCoreStandalone_DIR="$mrml"} >/dev/null
  fi
  echo "== building ($JOBS jobs)"
  if ! cmake --build "$BUILD_DIR" -j "$JOBS" >"$BUILD_DIR/build.log" 2>&1; then
    grep -E -A5 'error|Error' "$BUILD_DIR/build.log" | head -80 >&2
    echo "build failed: full log in $BUILD_DIR/build.log" >&2
    exit 3
  fi
  grep -E 'warning:' "$BUILD_DIR/build.log" | sort -u | head -20 || true
}

install_packages
configure_and_build

case "$mode" in
  demo)
    out=${DEMO_OUT:-$ROOT/out/demo}
    echo "== demo: $BUILD_DIR/Apps/mtfn/mtfn demo --out $out"
    "$BUILD_DIR/Apps/mtfn/mtfn" demo --out "$out"
    ;;
  test)
    echo "== tests"
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
esac
