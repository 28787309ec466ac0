#!/usr/bin/env bash
# Runs the paper's GridWorld sweeps (scenarios/paper/sweep-*.toml, ComA ones included when they
# exist), the attack x defense grid (scenarios/defenses/sweep-grid.toml) and the detector sweeps
# (scenarios/detection/sweep-{detectors,curves}.toml) and FedPG-BR's CartPole experiment
# (scenarios/fedpg/sweep-fedpg-{k,attacks}.toml) into runs/ and builds the report from them into
# report/. Prints the path of report/report.md.
# Usage: tools/report.sh [--jobs N] [--fedrl BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=2
fedrl=./build/fedrl
while [ $# -gt 0 ]; do
  case "$1" in
    --jobs) jobs="$2"; shift 2 ;;
    --fedrl) fedrl="$2"; shift 2 ;;
    *) echo "usage: tools/report.sh [--jobs N] [--fedrl BINARY]" >&2; exit 2 ;;
  esac
done
[ -x "$fedrl" ] || { echo "tools/report.sh: $fedrl not built (run tools/build.sh)" >&2; exit 2; }

dirs=()
for sweep in scenarios/paper/sweep-performance-fedrl.toml scenarios/paper/sweep-lambda-n.toml \
             scenarios/paper/sweep-vary-lr.toml scenarios/paper/sweep-vary-lr-multiadv.toml \
             scenarios/paper/sweep-vary-n.toml scenarios/paper/sweep-coma*.toml \
             scenarios/defenses/sweep-grid.toml scenarios/detection/sweep-detectors.toml \
             scenarios/detection/sweep-curves.toml scenarios/fedpg/sweep-fedpg-k.toml \
             scenarios/fedpg/sweep-fedpg-attacks.toml; do
  [ -e "$sweep" ] || continue  # the ComA glob matches nothing until those sweeps exist
  name=$(basename "$sweep" .toml)
  name=${name#sweep-}
  echo "tools/report.sh: sweep $sweep -> runs/$name"
  "$fedrl" sweep "$sweep" --jobs "$jobs" --quiet --out "runs/$name"
  dirs+=("runs/$name")
done
"$fedrl" report "${dirs[@]}" --out report
echo "report: $(pwd)/report/report.md"
