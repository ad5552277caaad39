#!/usr/bin/env bash
# Side-by-side timings of GADEN 3.0 and autogdm's filament engine on the same machine, in one
# series of interleaved runs (repeat r of every case before repeat r + 1).
#
#   scripts/gaden_anchor/compare.sh GADEN_CORE DDA [REPEATS] [BUILD_DIR]
#
# GADEN_CORE: a checkout of MAPIRlab/gaden_core; DDA: a checkout of PepeOjeda/DDA (its submodule).
# Builds gaden_bench.cpp against them with clang++ -O3 -fopenmp (needs libyaml-cpp-dev, libfmt-dev,
# libglm-dev, zlib1g-dev, libomp-dev), then runs GADEN with and without saving its filament lists
# every 1 s (OMP_NUM_THREADS 1 and 2), and BUILD_DIR/bin/bench-disperse at 0.1 m (100 and 1000
# filaments/s, 1 and 2 threads) and at 0.05 m (100/s). Prints the medians and minima and the
# ratios; the raw figures stay in a temporary folder it names.
set -euo pipefail
gaden=$(realpath "$1")
dda=$(realpath "$2")
repeats=${3:-5}
build=$(realpath "${4:-build}")
here=$(dirname "$(realpath "$0")")
out=$(mktemp -d /tmp/gaden-compare-XXXXXX)
# gaden_core's headers lean on transitive standard includes that newer libraries no longer give.
printf '#include <algorithm>\n#include <array>\n#include <cfloat>\n#include <cmath>\n#include <memory>\n#include <string>\n#include <vector>\n' > "$out/pre.hpp"
echo "compare: building GADEN's anchor in $out" >&2
clang++ -std=c++20 -O3 -fopenmp -include "$out/pre.hpp" -I"$gaden/include" -I"$dda/include" \
  -I"$gaden/src" "$here/gaden_bench.cpp" "$gaden"/src/{Environment,EnvironmentConfiguration,GasSource,RunningSimulation,Simulation,WindSequence}.cpp \
  -lyaml-cpp -lfmt -lz -o "$out/gaden-bench"
for r in $(seq 1 "$repeats"); do
  for threads in 1 2; do
    for rate in 100 1000; do
      for save in 0 1; do
        seconds=$(OMP_NUM_THREADS=$threads "$out/gaden-bench" $rate $save "$out/result" 2> /dev/null | cut -d' ' -f1)
        echo "$rate,$threads,$save,$seconds" >> "$out/gaden.csv"
      done
    done
  done
  "$build/bin/bench-disperse" --repeats 1 2> /dev/null | grep '^| [0-9]' >> "$out/ours.txt"
  "$build/bin/bench-disperse" --repeats 1 --cell 0.05 --rates 100 2> /dev/null | grep '^| [0-9]' >> "$out/ours005.txt"
  echo "compare: repeat $r of $repeats done" >&2
done
python3 - "$out" <<'PY'
import collections, statistics as st, sys
out = sys.argv[1]
gaden = collections.defaultdict(list)
for line in open(out + "/gaden.csv"):
    rate, threads, save, seconds = line.strip().split(",")
    gaden[(int(rate), int(threads), int(save))].append(float(seconds))
def ours(name):
    runs = collections.defaultdict(list)
    for line in open(out + "/" + name):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        runs[(int(cells[0]), int(cells[1]))].append(float(cells[2]))
    return runs
fine, coarse = ours("ours005.txt"), ours("ours.txt")
print("| rate, threads | GADEN no save | GADEN saving filaments each 1 s | autogdm, 61 dense frames "
      "| autogdm / GADEN-with-save |")
print("|---|---|---|---|---|")
for rate in (100, 1000):
    for threads in (1, 2):
        a, b, c = gaden[(rate, threads, 0)], gaden[(rate, threads, 1)], coarse[(rate, threads)]
        print(f"| {rate}/s, {threads} | {st.median(a):.3f} s (min {min(a):.3f}) | {st.median(b):.3f} s "
              f"(min {min(b):.3f}) | {st.median(c):.3f} s (min {min(c):.3f}) | medians "
              f"{st.median(c) / st.median(b):.2f}, minima {min(c) / min(b):.2f} |")
for threads in (1, 2):
    a, b = coarse[(100, threads)], fine[(100, threads)]
    print(f"100/s, {threads} thread(s): 0.05 m {st.median(b):.3f} s over 0.1 m {st.median(a):.3f} s "
          f"= {st.median(b) / st.median(a):.2f}")
for rate in (100, 1000):
    print(f"{rate}/s: 2 threads {st.median(coarse[(rate, 1)]) / st.median(coarse[(rate, 2)]):.2f} x "
          "faster than 1 (medians)")
print("raw figures:", out)
PY
