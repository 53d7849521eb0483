#!/usr/bin/env bash
# System libraries the GL peers need (EGL on Mesa). Installs them on Debian/Ubuntu with root; says what to install otherwise.
set -euo pipefail
pkgs="libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libgles2 libosmesa6"
missing=""
for p in $pkgs; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
[ -z "$missing" ] && exit 0
if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
  apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
else
  echo "bench-peers: install these system packages first:$missing" >&2
  exit 1
fi
