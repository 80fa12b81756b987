#!/usr/bin/env bash
# Configures and builds the sanitizer + fuzzing tree build-san/ (clang, ASan
# and UBSan on every target, libFuzzer coverage on the layers; see
# docs/reliability.md). Targets to build are the arguments (default: all).
#   bash tools/sanitized_build.sh fuzzers innermouth-tests
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang++ >/dev/null || { echo "sanitized_build: clang++ is missing (bash tools/setup.sh installs it)" >&2; exit 1; }
if [ ! -f build-san/build.ninja ]; then
  # -O1 with line tables only: the reports still name file and line, and
  # the build stays short enough for CI on 2 cores (docs/reliability.md).
  cmake -S . -B build-san -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    -DINNERMOUTH_SANITIZE=address,undefined -DINNERMOUTH_FUZZ=ON > build-san.log 2>&1 || { cat build-san.log; exit 1; }
fi
cmake --build build-san -j "$(nproc)" ${1:+--target "$@"} >> build-san.log 2>&1 || { grep -B2 -A8 "error:\|FAILED" build-san.log | tail -60; exit 1; }
