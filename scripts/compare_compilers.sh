#!/usr/bin/env bash
# Scores from the same data with two compilers: builds autogdm bench with Clang into
# /tmp/build-clang (the repository's build/ is GCC's), runs the nine built-ins on a dataset with
# both builds and compares runs.csv and tracks.csv byte for byte.
#
#   bash scripts/compare_compilers.sh DATASET [PROTOCOL OPTIONS...]
#   e.g. bash scripts/compare_compilers.sh ~/.cache/autogdm/suites/hard-v2 --rules swarmulator \
#          --agents 2 --run-length 200 --success-radius 1.0 --gas-sensor mox --sensor-rate 4 \
#          --never-time 0
set -euo pipefail
cd "$(dirname "$0")/.."
dataset=$1
shift
clang_build=${CLANG_BUILD:-/tmp/build-clang}
cmake -S . -B "$clang_build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF > /dev/null
cmake --build "$clang_build" -j"$(nproc)" --target autogdm-bench autogdm-plugin-host > /dev/null
cmake --build build -j"$(nproc)" --target autogdm-bench autogdm-plugin-host > /dev/null
args=()
for c in sniffy-bug:evolved sniffy-bug-prose:evolved pso ecoli random-walker dung-beetle \
         surge-cast gradient surge-map; do args+=(--controller "$c"); done
out=$(mktemp -d /tmp/autogdm-compilers-XXXXXX)
for pair in "gcc:build" "clang:$clang_build"; do
  name=${pair%%:*}
  "${pair#*:}/bin/autogdm-bench" --dataset "$dataset" "$@" "${args[@]}" --tracks all --quiet \
    --out "$out/$name" > /dev/null 2>&1 || [ $? -eq 3 ]
done
for f in runs.csv tracks.csv; do
  if cmp -s "$out/gcc/$f" "$out/clang/$f"; then
    echo "$f: identical ($(wc -l < "$out/gcc/$f") lines)"
  else
    echo "$f: DIFFERS: $(cmp "$out/gcc/$f" "$out/clang/$f" | head -1)"
  fi
done
echo "reports in $out"
