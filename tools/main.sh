#!/usr/bin/env bash
# The main job: installs what is missing, builds, runs the paper's GridWorld FedRL scenario,
# then the paper's GridWorld sweeps (FedRL and ComA-FedRL under the three attacks and none,
# learning rate, n, lambda-n, the r_th trade-off, a hiding adversary), the attack x defense
# grid, the detector sweeps and FedPG-BR's CartPole experiment, and writes the report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/build.sh
./build/fedrl run scenarios/paper/gridworld-fedrl.toml --out runs/gridworld-fedrl
bash tools/report.sh --jobs "$(nproc)"
