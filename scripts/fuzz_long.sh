#!/usr/bin/env bash
# Long, coverage-guided fuzzing of every reader of user input (the targets of tests/fuzz): builds
# fuzz-inputs with Clang's libFuzzer and AddressSanitizer into $FUZZ_BUILD (the autogdm libraries
# it reads with are instrumented for coverage), starts each target from the seeds and hostile
# inputs the mutation driver uses (build/bin/fuzz-inputs --write-seeds), runs it for MINUTES and
# prints one table row a target: executions, coverage, corpus size, crashes and where they are.
# CI runs the uninstrumented mutation driver for a few seconds a target instead (ctest -R Fuzz).
#
#   bash scripts/fuzz_long.sh [MINUTES_PER_TARGET (30)] [TARGET...]   (default: every target)
#   FUZZ_BUILD=/tmp/build-libfuzzer FUZZ_OUT=/tmp/autogdm-fuzz-long
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-30}
shift || true
targets=("$@")
if ((${#targets[@]} == 0)); then
  targets=(png pgm jpeg config suite field envjson stl walls gasbin gadenframe)
fi
build=${FUZZ_BUILD:-/tmp/build-libfuzzer}
out=${FUZZ_OUT:-/tmp/autogdm-fuzz-long}
flags="-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer -g"
cmake -S . -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=Release -DAUTOGDM_LIBFUZZER=ON -DCMAKE_C_FLAGS="$flags" \
  -DCMAKE_CXX_FLAGS="$flags" > "$out.cmake.log" 2>&1 || { tail -20 "$out.cmake.log"; exit 1; }
cmake --build "$build" -j"$(nproc)" --target fuzz-inputs > "$out.build.log" 2>&1 ||
  { tail -20 "$out.build.log"; exit 1; }
cmake --build build -j"$(nproc)" --target fuzz-inputs > /dev/null
mkdir -p "$out"
rm -rf "$out/seeds"
build/bin/fuzz-inputs --write-seeds "$out/seeds"

echo "| target | minutes | executions | coverage (edges) | features | corpus (inputs) | crashes |"
echo "|---|---|---|---|---|---|---|"
for t in "${targets[@]}"; do
  mkdir -p "$out/corpus/$t" "$out/crashes"
  set +e
  ASAN_OPTIONS=detect_leaks=0 AUTOGDM_FUZZ_TARGET="$t" "$build/bin/fuzz-inputs" \
    "$out/corpus/$t" "$out/seeds/$t" -max_total_time=$((minutes * 60)) -timeout=10 \
    -rss_limit_mb=4096 -print_final_stats=1 -artifact_prefix="$out/crashes/$t-" \
    > "$out/$t.log" 2>&1
  rc=$?
  set -e
  last=$(grep -E '^#[0-9]+' "$out/$t.log" | tail -1 || true)
  runs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$out/$t.log" | grep -oE '[0-9]+$' ||
    true)
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<< "$last")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<< "$last")
  corp=$(sed -nE 's/.* corp: ([0-9]+)\/.*/\1/p' <<< "$last")
  crashes=$(find "$out/crashes" -name "$t-*" | wc -l)
  echo "| $t | $minutes | ${runs:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | $crashes$( ((rc != 0)) && echo " (exit $rc, see $out/$t.log)") |"
done
