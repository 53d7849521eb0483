#!/usr/bin/env bash
# Set-up for `make demo` / `make test`: a .venv with the package and its test
# extras at the versions in requirements.lock (the ones CI tests), and a WebGPU
# adapter.  Second runs are fast: nothing is reinstalled unless pyproject.toml,
# the lock or EXTRAS changed.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
EXTRAS=${EXTRAS:-test}
SUDO=""
[ "$(id -u)" = 0 ] || SUDO="sudo"

is_debian() { [ -f /etc/debian_version ] && command -v apt-get >/dev/null 2>&1; }
can_apt() { is_debian && { [ "$(id -u)" = 0 ] || sudo -n true 2>/dev/null; }; }
apt_install() {
  echo "setup: installing $* with apt-get" >&2
  $SUDO apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "$@" >/dev/null
}

if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "setup: chiaroscuro needs Python 3.11 or newer as \`$PYTHON\` (set PYTHON=... to choose another)" >&2
  exit 1
fi

if [ ! -x .venv/bin/python ]; then
  if ! "$PYTHON" -m venv .venv 2>/dev/null; then
    rm -rf .venv
    if can_apt; then
      ver=$("$PYTHON" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
      apt_install "python${ver}-venv" || apt_install python3-venv
      "$PYTHON" -m venv .venv
    else
      echo "setup: \`$PYTHON -m venv\` failed; install your distribution's venv package (Debian/Ubuntu: python3-venv)" >&2
      exit 1
    fi
  fi
fi

stamp=.venv/.chiaroscuro-installed
want="$(cat pyproject.toml requirements.lock | sha256sum | cut -d' ' -f1) $EXTRAS"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: installing chiaroscuro[$EXTRAS] into .venv at the versions in requirements.lock" >&2
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null 2>&1 || true
  # -c: every package the lock names gets exactly that version (extras it does not cover, e.g. peers,
  # resolve around it).
  .venv/bin/python -m pip install -q -c requirements.lock -e ".[$EXTRAS]"
  echo "$want" > "$stamp"
fi

# The CSG tests compare with OpenSCAD's own exact meshes: install the program when we can
# (best effort — without it those tests skip with a reason).
if [ "${CHIAROSCURO_SKIP_OPENSCAD:-}" = "" ] && ! command -v openscad >/dev/null 2>&1 && can_apt; then
  apt_install openscad || echo "setup: could not install openscad; the OpenSCAD comparison tests will be skipped" >&2
fi

# The gallery test opens the page in a real headless browser: install Debian's Chromium when we can
# (best effort — without it that test skips with a reason).
if [ "${CHIAROSCURO_SKIP_CHROMIUM:-}" = "" ] && ! command -v chromium >/dev/null 2>&1 && can_apt; then
  apt_install chromium || echo "setup: could not install chromium; the gallery's browser test will be skipped" >&2
fi

# A WebGPU adapter: any Vulkan/Metal/D3D12 device, else lavapipe (Mesa's software Vulkan).
probe='import wgpu,sys; a=[x for x in wgpu.gpu.enumerate_adapters_sync() if x.info.get("backend_type")!="OpenGL"]; sys.exit(0 if a else 3)'
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
if ! .venv/bin/python -c "$probe" 2>/dev/null; then
  if can_apt; then
    apt_install mesa-vulkan-drivers libvulkan1
  else
    echo "setup: no WebGPU adapter found. Install a Vulkan driver: on Debian/Ubuntu \`apt-get install mesa-vulkan-drivers libvulkan1\` (Mesa's lavapipe runs on the CPU); elsewhere your GPU vendor's Vulkan driver." >&2
    exit 1
  fi
  if ! .venv/bin/python -c "$probe" 2>/dev/null; then
    echo "setup: still no WebGPU adapter after installing mesa-vulkan-drivers; run \`.venv/bin/chiaroscuro info\` to see why" >&2
    exit 1
  fi
fi
