#!/usr/bin/env bash
# Mutation testing of the unit tests: applies each one-line mutant of tools/mutants.txt to the
# source tree in turn, rebuilds the unit-test binary, runs it, and counts the mutant killed if
# the tests fail (or time out), survived if they pass. A mutant that does not build is reported
# and not counted. Prints each mutant's fate, then the score and the survivors. Slow (one rebuild
# per mutant): not part of CI; its last result is in docs/testing.md.
#
# tools/mutants.txt: one mutant a line, fields separated by " ||| ": FILE ||| FROM ||| TO ||| WHY.
# Every occurrence of FROM in FILE becomes TO (FROM occurs once in most; twice where one rule has
# two code paths that must change together, as Krum's neighbour count); "\n" in FROM and TO is a
# line break. Lines starting with '#' and blank lines are skipped.
#
# Usage: tools/mutants.sh [BUILD_DIR] [FILTER]   (default build/; FILTER: only mutants whose line
# contains it). The tree is restored after each mutant and on exit (even on Ctrl-C).
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
filter=${2:-}
list=tools/mutants.txt
[[ -x $build/tests/fedrl_tests ]] || { echo "mutants: build $build first (tools/build.sh)"; exit 2; }
backup=$(mktemp -d)
current=""
restore() {
  if [[ -n $current ]]; then cp "$backup/file" "$current"; touch "$current"; current=""; fi
}
trap 'restore; rm -rf "$backup"' EXIT
trap 'exit 130' INT TERM
killed=0 survived=0 stillborn=0 n=0
survivors=()
while IFS= read -r line; do
  [[ -z $line || $line == \#* ]] && continue
  [[ -n $filter && $line != *"$filter"* ]] && continue
  n=$((n + 1))
  file=${line%% ||| *}
  rest=${line#* ||| }
  if [[ ! -f $file ]]; then echo "mutant $n: $file: no such file"; exit 2; fi
  cp "$file" "$backup/file"
  current=$file
  # Replace every occurrence of FROM by TO (python: no escaping of the text needed).
  if ! python3 - "$file" "$rest" <<'PY'; then
import sys
path, rest = sys.argv[1], sys.argv[2]
parts = rest.split(" ||| ")
if len(parts) != 3:
    sys.exit(f"expected FILE ||| FROM ||| TO ||| WHY, found {len(parts) + 1} fields")
src, dst = (x.replace("\\n", "\n") for x in parts[:2])
text = open(path).read()
if src not in text:
    sys.exit(f"{path}: {src!r} not found")
open(path, "w").write(text.replace(src, dst))
PY
    echo "mutant $n: cannot apply: $line"
    restore
    exit 2
  fi
  if ! nice -n 10 cmake --build "$build" --target fedrl_tests -j2 >"$backup/build.log" 2>&1; then
    stillborn=$((stillborn + 1))
    echo "mutant $n: does not build: $line"
  elif timeout 600 "$build/tests/fedrl_tests" --minimal >"$backup/test.log" 2>&1; then
    survived=$((survived + 1))
    survivors+=("$line")
    echo "mutant $n: SURVIVED: $line"
  else
    killed=$((killed + 1))
    echo "mutant $n: killed: ${line##* ||| }"
  fi
  restore
done <"$list"
# Rebuild the unmutated binary, so that the build directory is left as it was.
nice -n 10 cmake --build "$build" --target fedrl_tests -j2 >/dev/null 2>&1
counted=$((killed + survived))
if [[ $counted -eq 0 ]]; then echo "mutants: none run"; exit 2; fi
score=$(awk -v k=$killed -v c=$counted 'BEGIN { printf "%.1f", 100 * k / c }')
echo "mutants: $killed of $counted killed ($score%), $survived survived, $stillborn did not build"
for s in "${survivors[@]}"; do echo "  survivor: $s"; done
