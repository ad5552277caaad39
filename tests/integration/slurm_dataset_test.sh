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
# The same recipe built locally, one at a time: the same arrays as through Slurm (whose tasks had
# one CPU each: the CFD process count is the recipe's, not the task's).
"$bin/autogdm" dataset build --out "$work/local" --count 2 --seed 4 \
  --config "$source_dir/datasets/presets/tiny.yaml" --jobs 1 --quiet
/usr/bin/python3 - "$work/set" "$work/local" <<'PY'
import sys
import h5py
import hdf5plugin  # noqa: F401 (the zstd filter)
import numpy as np
slurm, local = sys.argv[1], sys.argv[2]
compared = 0
for env in ("env-0000", "env-0001"):
    for name, field in (("gas.h5", "concentration"), ("wind.h5", "wind")):
        with h5py.File("%s/%s/%s" % (slurm, env, name)) as a, h5py.File("%s/%s/%s" % (local, env, name)) as b:
            for key in (field, "time", "occupancy"):
                assert np.array_equal(a[key][...], b[key][...]), (env, name, key)
                compared += 1
print("slurm and local builds: %d arrays identical" % compared)
PY
