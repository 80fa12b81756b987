#!/usr/bin/env bash
# Runs one libFuzzer harness (fuzz/fuzz_TARGET.cpp) for SECONDS:
#   bash tools/fuzz.sh gltf 900          # or fuzz_gltf
#   bash tools/fuzz.sh --all 20          # every harness, two at a time
#   bash tools/fuzz.sh --prepare         # build and write the seeds only (ctest's sanitized.build)
# Builds build-san/ first (tools/sanitized_build.sh), writes the seed corpora
# from the synthetic speaker (build-san/fuzz/seeds/, innermouth-fuzz-seeds),
# keeps what the fuzzer finds in build-san/fuzz/corpus/TARGET/, and a
# crashing, leaking, hanging (> 10 s) or memory-hungry (> 1 GB resident, or
# one allocation > 256 MB) input in build-san/fuzz/findings/TARGET/.
# Prints one summary line per harness; exits 1 when any found something.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { echo "usage: bash tools/fuzz.sh TARGET|--all SECONDS (targets: $(ls fuzz/fuzz_*.cpp | sed 's|fuzz/fuzz_||; s|\.cpp||' | tr '\n' ' '))" >&2; exit 2; }
F=build-san/fuzz
# --prepare: build the tree (harnesses and the host tests) and the seeds, run nothing.
prepare() {
  bash tools/sanitized_build.sh fuzzers innermouth-host-tests
  if [ ! -f $F/seeds/.done ]; then  # written aside and moved, so concurrent runs do not mix
    local tmp=$F/seeds.tmp-$$
    rm -rf $tmp
    build-san/innermouth-fuzz-seeds $tmp > /dev/null
    touch $tmp/.done
    mv -T $tmp $F/seeds 2>/dev/null || rm -rf $tmp
  fi
}
if [ "${1:-}" = "--prepare" ] && [ $# -eq 1 ]; then prepare; exit 0; fi
[ $# -eq 2 ] || usage
[[ "$2" =~ ^[0-9]+$ ]] && [ "$2" -gt 0 ] || usage
secs=$2
all=$(ls fuzz/fuzz_*.cpp | sed 's|fuzz/fuzz_||; s|\.cpp||')
if [ "$1" = "--all" ]; then targets=$all; else
  t=${1#fuzz_}
  echo "$all" | grep -qx "$t" || usage
  targets=$t
fi
prepare

run_one() {
  local t=$1 log=$F/log/$1.log rc
  mkdir -p $F/corpus/$t $F/findings/$t $F/log
  # ASan/UBSan stop at the first report; libFuzzer's own limits name hangs and memory.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:allocator_may_return_null=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 LSAN_OPTIONS=suppressions=$PWD/tools/lsan.supp:print_suppressions=0 \
  build-san/fuzz_$t $F/corpus/$t $F/seeds/$t -max_total_time=$secs -timeout=10 -rss_limit_mb=1024 \
    -malloc_limit_mb=256 -print_final_stats=1 -artifact_prefix=$F/findings/$t/ > $log 2>&1 && rc=0 || rc=$?
  local runs cov ft n
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' $log | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' $log | tail -1 | grep -o '[0-9]*' || echo "?")
  ft=$(grep -o 'ft: [0-9]*' $log | tail -1 | grep -o '[0-9]*' || echo "?")
  n=$(ls $F/corpus/$t | wc -l)
  if [ $rc -eq 0 ]; then
    echo "fuzz_$t: $runs runs in $secs s, cov $cov, ft $ft, corpus $n inputs, no finding"
  else
    echo "fuzz_$t: FOUND something after $runs runs (exit $rc); input in $F/findings/$t/, log $log:"
    grep -m1 -E "ERROR: |runtime error|fuzz: unexpected|deadly signal|timeout|out-of-memory" $log || tail -5 $log
    return 1
  fi
}

fail=0
set -- $targets
while [ $# -gt 0 ]; do
  # Two at a time on the 2-core machine.
  run_one "$1" & p1=$!
  p2=""
  if [ $# -gt 1 ]; then run_one "$2" & p2=$!; fi
  wait $p1 || fail=1
  [ -z "$p2" ] || wait $p2 || fail=1
  shift; [ $# -gt 0 ] && shift
done
exit $fail
