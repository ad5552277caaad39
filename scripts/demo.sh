#!/usr/bin/env bash
# The main job on a fresh machine: install, build, then run the whole pipeline (generate, mesh,
# solve, disperse) on one generated environment, score the built-in GSL controllers on it and
# show what came out.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out=${1:-demo-output/env-0}
rm -rf "$out"
build/bin/autogdm run "$out" --config datasets/presets/demo.yaml
build/bin/autogdm render "$out" --out "$out/pics" --log > /dev/null
echo
build/bin/autogdm inspect "$out/gas.h5"
echo
echo "score table of the built-in controllers (3 agents, 100 s runs, 10 repeats, 95 % CIs):"
build/bin/autogdm bench --config datasets/presets/demo.yaml --dataset "$out" --out "$out/bench" --quiet
echo
echo "environment folder: $out (pictures in $out/pics, benchmark report in $out/bench)"
for f in env.json occupancy.png flow_volume.stl boundaries.json wind.h5 gas.h5; do
  printf '  %-16s %10d bytes\n' "$f" "$(stat -c %s "$out/$f")"
done
