#!/usr/bin/env bash
# The Slurm executor through a real single-node Slurm on this machine: two tiny environments as a
# job array, then the collect job; the dataset must verify. Skipped (77) without root or Slurm.
set -euo pipefail
bin=$1
source_dir=$2
if [ "$(id -u)" -ne 0 ] || ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  echo "skipped: needs root and the slurm-wlm and munge packages (scripts/setup.sh)"
  exit 77
fi
work=$(mktemp -d /tmp/autogdm-slurm-XXXXXX)
cleanup() {
  local rc=$?
  "$source_dir/scripts/slurm_local.sh" stop "$work/slurm" || true
  # A leftover temporary folder is worth a warning, not a failed test.
  rm -rf "$work" 2> /dev/null || { sleep 2; rm -rf "$work"; } || echo "warning: could not remove $work" >&2
  exit "$rc"
}
trap cleanup EXIT
eval "$("$source_dir/scripts/slurm_local.sh" start "$work/slurm")"
"$bin/autogdm" dataset build --out "$work/set" --count 2 --seed 4 \
  --config "$source_dir/datasets/presets/tiny.yaml" --executor slurm --jobs 2 --slurm-cpus 1 \
  --slurm-mem 2G --wait
test -f "$work/set/slurm/build.sbatch"
grep -q -- "--array=0-1%2" "$work/set/slurm/build.sbatch"
"$bin/autogdm" dataset verify "$work/set"
python3 - "$work/set/manifest.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
assert m["done"] == 2, m["done"]
assert all(e["status"] == "done" for e in m["environments"])
print("slurm dataset: 2 environments done and verified")
PY
