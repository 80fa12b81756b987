#!/usr/bin/env bash
# The whole test suite (build-san/innermouth-tests: GPU tests on lavapipe and
# the CLI tests, whose innermouth is build-san's too) under ASan, UBSan and
# LeakSanitizer, in SHARDS processes side by side (default 2). Any report, in
# the test process or in any innermouth it starts, fails the run: reports go
# to files (log_path), which must not exist at the end. About 31 minutes on
# the 2-core machine (docs/reliability.md); not part of ctest.
#   bash tools/sanitized_suite.sh                    # every test
#   bash tools/sanitized_suite.sh --gtest_filter=Render.*
#
# lavapipe and the validation layer are preloaded: the Vulkan loader unloads
# them at vkDestroyInstance, and LeakSanitizer, which runs at exit, then
# reports their allocations as leaks from "<unknown module>" that no
# suppression can name. Kept loaded, they report nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/sanitized_build.sh innermouth innermouth-tests  # incremental: the binaries tested are today's
shards=${SHARDS:-2}
out=$(mktemp -d /tmp/im-sanitized-suite.XXXXXX)
preload=""
for lib in libvulkan_lvp.so libVkLayer_khronos_validation.so; do
  p=$(ls /usr/lib/*/$lib 2>/dev/null | head -1 || true)
  [ -n "$p" ] && preload="$preload $p"
done
export LD_PRELOAD="${preload# }"
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:exitcode=86:detect_stack_use_after_return=1:log_path=$out/asan
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:exitcode=86:log_path=$out/ubsan
export LSAN_OPTIONS=suppressions=$PWD/tools/lsan.supp:print_suppressions=0
export GTEST_TOTAL_SHARDS=$shards
start=$(date +%s)
pids=()
for ((i = 0; i < shards; i++)); do
  (cd build-san && GTEST_SHARD_INDEX=$i ./innermouth-tests "$@" > "$out/shard$i.log" 2>&1) & pids+=($!)
done
fail=0
for ((i = 0; i < shards; i++)); do
  if wait "${pids[$i]}"; then :; else echo "sanitized_suite: shard $i failed (exit $?): $out/shard$i.log"; fail=1; fi
done
passed=$(cat "$out"/shard*.log | grep -c '^\[       OK' || true)
failed=$(cat "$out"/shard*.log | grep -c '^\[  FAILED  \] .* ([0-9]* ms)$' || true)  # one line a failed test
reports=$(ls "$out" | grep -cE '^(asan|ubsan)\.' || true)
echo "sanitized_suite: $passed passed, $failed failed, $reports sanitizer reports, $(( $(date +%s) - start )) s ($out)"
[ "$reports" -eq 0 ] || { echo "sanitized_suite: reports:"; ls "$out"/*san.*; head -20 "$(ls "$out"/*san.* | head -1)"; fail=1; }
exit $fail
