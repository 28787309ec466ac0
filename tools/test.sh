#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test: the unit tests and end-to-end tests
# (ctest), then the unit tests again under AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
bash tools/build.sh
(cd build && ctest --output-on-failure)
echo "fedrl: the same fingerprints under clang++ and libc++ (tools/compilers.sh)"
bash tools/compilers.sh
echo "fedrl: sanitizer build (ASan + UBSan)"
# -O1: the sanitizers' usual level (at -O0 Eigen's code runs about 15 times slower; the fingerprints
# are the same at every level, which the golden tests check here too).
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DFEDRL_SANITIZE=ON >/dev/null
cmake --build build-asan -j "$(nproc)" --target fedrl_tests fedrl
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure)
