#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the paper's GridWorld FedRL scenario.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/build.sh
./build/fedrl run scenarios/paper/gridworld-fedrl.toml --out runs/gridworld-fedrl
