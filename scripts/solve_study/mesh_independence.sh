#!/usr/bin/env bash
# Mesh independence of the exported wind: each environment solved at the mesh the options give
# and with the background cell halved (`--background-cell 0.1`, the same other options), then the
# relative RMS of their velocities over the free cells (relative_rms.py).
#
#   scripts/solve_study/mesh_independence.sh OUT ["CASE OPTIONS"] ["SOLVE OPTIONS"]
#
# Environments: classic 6 x 6 m, envgen and case seeds $SEEDS (1500 1501 1502). Results in
# OUT/rms.txt, wall times in OUT/times.txt. Uses the `autogdm` on PATH; h5py from /usr/bin/python3
# with HDF5_PLUGIN_PATH (default: build/hdf5-plugins of this checkout) for the zstd filter.
set -u
here=$(dirname "$(realpath "$0")")
out=$1; copts=${2:-}; sopts=${3:-}
seeds=${SEEDS:-1500 1501 1502}
export HDF5_PLUGIN_PATH=${HDF5_PLUGIN_PATH:-$here/../../build/hdf5-plugins}
mkdir -p "$out"
for s in $seeds; do
  d=$out/env-$s
  if [ ! -f "$d/flow_volume.stl" ]; then
    rm -rf "$d"
    autogdm envgen --out "$d" --preset classic --size 6x6 --seed "$s" > "$out/log-$s.txt" 2>&1
    autogdm stl "$d" >> "$out/log-$s.txt" 2>&1
  fi
  for variant in base half; do
    v=$out/$variant-$s
    rm -rf "$v"; cp -r "$d" "$v"; rm -rf "$v/case" "$v/cfd" "$v/wind.h5" "$v/boundaries.json"
    extra=""; [ $variant = half ] && extra="--background-cell 0.1"
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086  # the options are words
    autogdm case "$v" --seed "$s" $copts $extra >> "$out/log-$s-$variant.txt" 2>&1 &&
      autogdm solve "$v" $sopts >> "$out/log-$s-$variant.txt" 2>&1
    rc=$?
    t1=$(date +%s.%N)
    echo "$s $variant $(echo "$t1 - $t0" | bc) s rc=$rc" >> "$out/times.txt"
  done
  /usr/bin/python3 "$here/relative_rms.py" "$out/base-$s" "$out/half-$s" | tee -a "$out/rms.txt"
done
