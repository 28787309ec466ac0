#!/usr/bin/env bash
# Configures and builds fedrl in build/ (Release). Usage: tools/build.sh [extra cmake args]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build build -j "$(nproc)"
# Debian's python3 finds the Python module of this build (python/README.md): a .pth file naming
# build/python in its site folder for local packages, when that folder can be written (root).
site=$(/usr/bin/python3 -c 'import site; print(site.getsitepackages()[0])' 2>/dev/null || true)
if [[ -d build/python/fedrl && -n "$site" ]] && mkdir -p "$site" 2>/dev/null && [[ -w "$site" ]]; then
  echo "$PWD/build/python" >"$site/fedrl-build.pth"
fi
