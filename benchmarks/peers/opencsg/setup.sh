#!/usr/bin/env bash
# OpenCSG side-by-side peer: installs the system packages (Debian/Ubuntu, as root) and builds the harness.
#   benchmarks/peers/opencsg/setup.sh [BUILD_DIR]      (default: $TMPDIR/chiaroscuro-opencsg)
# openscad is optional here: tests/csg/test_openscad.py uses it for OpenSCAD's example files.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-${TMPDIR:-/tmp}/chiaroscuro-opencsg}"
pkgs="libopencsg-dev libglew-dev libegl-dev libgl-dev libglu1-mesa-dev g++ libegl-mesa0 libgl1-mesa-dri openscad"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
  else
    echo "opencsg peer: install these system packages first:$missing" >&2
    exit 1
  fi
fi
mkdir -p "$build"
g++ -O2 -std=c++17 -o "$build/ocsg_models" "$here/ocsg_models.cpp" -lopencsg -lGLEW -lEGL -lGL -lGLU
echo "$build/ocsg_models"
