#!/usr/bin/env bash
# Prints "FILE FINGERPRINT PARAMS_FINGERPRINT" for every shipped run scenario (not the sweeps), so
# a change can be checked against the fingerprints before it:
#   tools/fingerprints.sh > before.txt; (change); tools/fingerprints.sh > after.txt; diff before.txt after.txt
# AutoNav scenarios run 100 episodes and bench-100000 2 (the full runs take minutes); --full runs
# them whole.
# With --runner BIN it runs each through BIN (a fedrl-fingerprints program, which prints the two
# fingerprints; tools/compilers.sh gives it builds of other compilers) instead of fedrl run, and
# prints "FILE skipped (simgrid)" for the scenarios that need the simgrid network it lacks.
# Usage: tools/fingerprints.sh [--full] [FEDRL_BINARY | --runner FEDRL_FINGERPRINTS_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
full=0
if [[ ${1:-} == --full ]]; then full=1; shift; fi
runner=""
if [[ ${1:-} == --runner ]]; then runner=${2:?--runner needs a program}; shift 2; fi
fedrl=${1:-./build/fedrl}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for f in scenarios/paper/*.toml scenarios/examples/*.toml scenarios/defenses/*.toml scenarios/detection/*.toml \
  scenarios/control/*.toml scenarios/fedpg/*.toml tests/data/golden/*.toml; do
  case $(basename "$f") in sweep-*) continue ;; esac
  grep -q '^scenario *=' "$f" && continue  # a sweep file by another name (detection/benchmark.toml)
  extra=()
  if [[ $full -eq 0 && $(basename "$f") == autonav-* ]]; then extra=(--set run.episodes=100 --set run.eval_episodes=5); fi
  if [[ $full -eq 0 && $(basename "$f") == bench-100000.toml ]]; then extra=(--set run.episodes=2); fi
  if [[ -n $runner ]]; then
    sets=()
    for ((i = 1; i < ${#extra[@]}; i += 2)); do sets+=("${extra[$i]}"); done
    rc=0
    out=$("$runner" "$f" "${sets[@]}" 2>"$work/err") || rc=$?
    if [[ $rc -eq 3 ]]; then echo "$f skipped (simgrid)"; continue; fi
    [[ $rc -eq 0 ]] || { cat "$work/err" >&2; echo "fingerprints: $runner failed on $f (exit $rc)" >&2; exit 1; }
    echo "$f $out"
    continue
  fi
  "$fedrl" run "$f" "${extra[@]}" --out "$work/run" --quiet >/dev/null
  fp=$(sed -n 's/.*"fingerprint": "\([0-9a-f]*\)".*/\1/p' "$work/run/summary.json" | head -1)
  pf=$(sed -n 's/.*"params_fingerprint": "\([0-9a-f]*\)".*/\1/p' "$work/run/summary.json" | head -1)
  echo "$f $fp $pf"
done
