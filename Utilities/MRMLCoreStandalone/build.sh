#!/usr/bin/env bash
# MRMLCoreStandalone: 3D Slicer 5.2.2's MRMLCore (with vtkAddon, vtkITK, vtkTeem,
# vtkSegmentationCore) built against Debian's VTK 9.1 and ITK 5.2 without Slicer, so that the
# MRML node library (MRML/) is compiled, linked and tested for real in the standalone build.
#
#   Utilities/MRMLCoreStandalone/build.sh      prints MRMLCoreStandalone_DIR=<dir> last
#
# Where the Slicer sources come from, in order:
#   1. the team's local copy, ../shared/tools/mrml-standalone (pinned sources and this same
#      scaffolding): its own build.sh runs, with its cache (~/.cache/mrmlcore-standalone-5.2.2);
#   2. Slicer's public repository at v5.2.2 and vtkAddon at Slicer 5.2.2's pin, cloned once
#      into the cache, built with the scaffolding in this folder (CMakeLists.txt, cmake/,
#      compat/: a copy of that tool's, which README.md there explains);
#   3. neither (no copy, no git or no network): exit 3 with the reason; the node tests then
#      report themselves skipped.
# About 13 minutes on 2 cores the first time, seconds afterwards (the cache lives outside the
# clone). Environment: MRML_STANDALONE_ROOT (cache folder), JOBS (default: all cores).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
PROJECT=$(cd "$HERE/../.." && pwd)
JOBS=${JOBS:-$(nproc)}
export JOBS

# Its physical path: the tool's cache stamp includes the path it runs from, so reaching it
# through a symbolic link (../shared -> /work/shared) would discard a finished build.
LOCAL_TOOL=$(cd "$PROJECT/../shared/tools/mrml-standalone" 2>/dev/null && pwd -P || true)
if [ -n "$LOCAL_TOOL" ] && [ -x "$LOCAL_TOOL/build.sh" ] && [ -f "$LOCAL_TOOL/sources.tar.xz" ]; then
  echo "== MRMLCoreStandalone from the local copy $LOCAL_TOOL" >&2
  exec "$LOCAL_TOOL/build.sh"
fi

SLICER_TAG=v5.2.2
VTKADDON_PIN=fb7edc86fc16ace43398f6743eff5a47f8ca0328
ROOT=${MRML_STANDALONE_ROOT:-${XDG_CACHE_HOME:-$HOME/.cache}/mtfn-mrmlcore-standalone-5.2.2}
echo "== MRMLCoreStandalone from Slicer's public repository ($SLICER_TAG) into $ROOT" >&2
command -v git >/dev/null || { echo "MRMLCoreStandalone: git is missing and there is no local copy" >&2; exit 3; }
mkdir -p "$ROOT/src"
if [ ! -f "$ROOT/src/Slicer/Libs/MRML/Core/vtkMRMLNode.h" ]; then
  rm -rf "$ROOT/src/Slicer"
  git clone --quiet --depth 1 --branch "$SLICER_TAG" --filter=blob:none --sparse \
      https://github.com/Slicer/Slicer.git "$ROOT/src/Slicer" \
    && git -C "$ROOT/src/Slicer" sparse-checkout set Libs CMake \
    || { rm -rf "$ROOT/src/Slicer"; echo "MRMLCoreStandalone: cannot clone Slicer $SLICER_TAG" >&2; exit 3; }
fi
if [ ! -f "$ROOT/src/vtkAddon/CMakeLists.txt" ]; then
  rm -rf "$ROOT/src/vtkAddon"
  { git init --quiet "$ROOT/src/vtkAddon" \
    && git -C "$ROOT/src/vtkAddon" fetch --quiet --depth 1 https://github.com/Slicer/vtkAddon.git "$VTKADDON_PIN" \
    && git -C "$ROOT/src/vtkAddon" checkout --quiet FETCH_HEAD; } \
    || { rm -rf "$ROOT/src/vtkAddon"; echo "MRMLCoreStandalone: cannot fetch vtkAddon $VTKADDON_PIN" >&2; exit 3; }
fi
stamp=$(cat "$HERE/CMakeLists.txt" "$HERE"/cmake/*/CMakeLists.txt "$HERE"/compat/* | sha256sum | cut -c1-16)
if [ "$(cat "$ROOT/scaffold.stamp" 2>/dev/null)" != "$stamp" ]; then rm -rf "$ROOT/build"; fi
if [ ! -f "$ROOT/build/CMakeCache.txt" ]; then
  cmake -S "$HERE" -B "$ROOT/build" -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
        -DSLICER_SOURCE_DIR="$ROOT/src/Slicer" -DVTKADDON_SOURCE_DIR="$ROOT/src/vtkAddon" >"$ROOT/configure.log" 2>&1 \
    || { tail -30 "$ROOT/configure.log" >&2; echo "MRMLCoreStandalone: configure failed: $ROOT/configure.log" >&2; exit 3; }
  echo "$stamp" > "$ROOT/scaffold.stamp"
fi
cmake --build "$ROOT/build" -j "$JOBS" >"$ROOT/build.log" 2>&1 \
  || { grep -E -A5 'error' "$ROOT/build.log" | head -60 >&2; echo "MRMLCoreStandalone: build failed: $ROOT/build.log" >&2; exit 3; }
echo "MRMLCoreStandalone_DIR=$ROOT/build"
