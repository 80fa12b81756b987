#!/usr/bin/env bash
# The host tests (no Vulkan, no detail layer, no CLI; innermouth-host-tests)
# built with ASan and UBSan in build-san/ (tools/sanitized_build.sh). Any
# sanitizer report fails the run. Arguments go to the test binary
# (--gtest_filter=...).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build-san/innermouth-host-tests ] || bash tools/sanitized_build.sh innermouth-host-tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tools/lsan.supp:print_suppressions=0
exec build-san/innermouth-host-tests "$@"
