#!/usr/bin/env bash
# The main job on a fresh machine: install, build, then run the pipeline on one small generated
# environment and say where its files are.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out=${1:-demo-output/env-0}
rm -rf "$out"
build/bin/autogdm run "$out" --config datasets/presets/demo.yaml
echo
echo "environment folder: $out"
for f in env.json occupancy.png flow_volume.stl walls.stl; do
  printf '  %-16s %8d bytes\n' "$f" "$(stat -c %s "$out/$f")"
done
