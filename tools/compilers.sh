#!/usr/bin/env bash
# Same bits on other compilers, standard libraries and optimisation levels: builds fedrl-fingerprints
# (the library layers alone) with each, runs every shipped run scenario and the golden files
# through it (tools/fingerprints.sh --runner), and compares with the main build's. A difference
# fails, naming the scenario. Default: clang++-16 with libc++ at -O2 against the main build (g++
# with libstdc++ at -O3): one build that differs from the main one in all three. --all adds
# clang++-16 / libc++ -O3 and g++ / libstdc++ -O2. The simgrid scenarios are left out (the SimGrid
# module needs libstdc++; fedrl-fingerprints builds without it).
# Usage: tools/compilers.sh [--all] [MAIN_BUILD_DIR]   (builds go to build-compilers/)
set -euo pipefail
cd "$(dirname "$0")/.."
all=0
if [[ ${1:-} == --all ]]; then all=1; shift; fi
main=${1:-build}
configs=("clang16-libcxx-O2|clang++-16|ON|-O2")
if [[ $all -eq 1 ]]; then
  configs+=("clang16-libcxx-O3|clang++-16|ON|-O3" "gcc-libstdcxx-O2|g++|OFF|-O2")
fi
command -v clang++-16 >/dev/null || { echo "compilers: clang++-16 is missing (tools/setup.sh installs it)" >&2; exit 1; }
cmake --build "$main" --target fedrl-fingerprints -j "$(nproc)" >/dev/null
reference=$(mktemp)
trap 'rm -f "$reference" "$reference".*' EXIT
bash tools/fingerprints.sh --runner "$main/fedrl-fingerprints" > "$reference"
echo "compilers: $(grep -vc skipped "$reference") scenarios fingerprinted by the main build ($(grep -c skipped "$reference") simgrid ones left out)"
status=0
for c in "${configs[@]}"; do
  IFS='|' read -r name cxx libcxx opt <<< "$c"
  dir=build-compilers/$name
  echo "compilers: building $name"
  CXX=$cxx cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="$opt -DNDEBUG" \
    -DFEDRL_LIBCXX="$libcxx" -DFEDRL_MIMALLOC=OFF -DFEDRL_PYTHON=OFF >/dev/null
  cmake --build "$dir" --target fedrl-fingerprints -j "$(nproc)" >/dev/null
  bash tools/fingerprints.sh --runner "$dir/fedrl-fingerprints" > "$reference.$name"
  if diff -q "$reference" "$reference.$name" >/dev/null; then
    echo "compilers: $name: every fingerprint the same"
  else
    status=1
    echo "compilers: $name gives other fingerprints for:" >&2
    diff "$reference" "$reference.$name" | sed -n 's/^> \([^ ]*\) .*/  \1/p' >&2
  fi
done
exit $status
