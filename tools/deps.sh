#!/usr/bin/env bash
# The dependency sets beside the locked .venv of `make test` (tools/setup.sh), made with uv:
#   lock    rewrite requirements.lock: the newest versions pyproject.toml allows, one version per package
#           for every Python (>= 3.11) and platform, test extra included (`make lock`; then `make test`)
#   latest  .venv-latest: the newest versions pyproject.toml allows today, resolved afresh (`make test-latest`)
#   min     .venv-min: every direct dependency at the floor pyproject.toml declares (`make test-min`)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
UV=.venv-tools/bin/uv

# uv in a venv of its own, so neither the locked .venv nor the system Python gets it.
if [ ! -x "$UV" ]; then
  echo "deps: installing uv into .venv-tools" >&2
  "$PYTHON" -m venv .venv-tools
  .venv-tools/bin/python -m pip install -q "uv>=0.13,<0.14"
fi

# resolved_venv DIR RESOLUTION: DIR holds exactly what RESOLUTION picks for chiaroscuro[test] on $PYTHON.
resolved_venv() {
  local dir=$1 resolution=$2
  [ -x "$dir/bin/python" ] || "$UV" venv -q -p "$PYTHON" "$dir"
  # --upgrade: resolve afresh every run, never keep what an earlier run picked.
  "$UV" pip compile -q --upgrade pyproject.toml --extra test --resolution "$resolution" \
    -p "$dir/bin/python" --no-header > "$dir/resolved.txt"
  VIRTUAL_ENV=$PWD/$dir "$UV" pip sync -q -p "$dir/bin/python" "$dir/resolved.txt"
  VIRTUAL_ENV=$PWD/$dir "$UV" pip install -q -p "$dir/bin/python" --no-deps -e .
  echo "deps: $dir ($resolution): $(grep -o '^[A-Za-z0-9_.-]*==[^ ;]*' "$dir/resolved.txt" | tr '\n' ' ')" >&2
}

case "${1:-}" in
  lock)
    "$UV" pip compile -q --upgrade pyproject.toml --extra test --universal --fork-strategy fewest \
      --python-version 3.11 --custom-compile-command "make lock" -o requirements.lock
    echo "deps: wrote requirements.lock; run \`make test\` before committing it" >&2 ;;
  latest) resolved_venv .venv-latest highest ;;
  min) resolved_venv .venv-min lowest-direct ;;
  *) echo "usage: tools/deps.sh lock|latest|min" >&2; exit 2 ;;
esac
