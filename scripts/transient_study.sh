#!/usr/bin/env bash
# Steady against transient wind on COUNT generated environments (issue 31 item 2): builds them
# with the default recipe (steady simpleFoam), then solves copies with pimpleFoam (--spin-up
# SPIN s, frames every second up to END s) and disperses again with the recorded options; prints
# each environment's CFD time both ways, how far the transient's mean wind is from the steady
# wind (RMS of the difference over free cells at the source's height, relative to the steady RMS
# speed), the plume statistics of scripts/autogdm_2021/env_stats.py, and the success of three
# built-ins on both sets (20 runs an environment, the sniffy-bug-2021 protocol).
#
#   bash scripts/transient_study.sh OUT [COUNT (10)] [SEED (3101)] [SPIN (5)] [END (10)]
set -euo pipefail
cd "$(dirname "$0")/.."
out=$1
count=${2:-10}
seed=${3:-3101}
spin=${4:-5}
end=${5:-10}
bin=${AUTOGDM_BIN:-build/bin}
mkdir -p "$out"
"$bin/autogdm" dataset build --out "$out/steady" --count "$count" --seed "$seed" --preset classic
mkdir -p "$out/transient"
echo "environment,steady_solve_s,transient_solve_s" > "$out/times.csv"
for env in "$out"/steady/env-*; do
  name=$(basename "$env")
  [ -f "$env/gas.h5" ] || continue
  copy="$out/transient/$name"
  if [ ! -f "$copy/gas.h5" ] || [ ! -f "$copy/.transient" ]; then
    rm -rf "$copy"
    cp -r "$env" "$copy"
    "$bin/autogdm" solve "$copy" --solver pimpleFoam --spin-up "$spin" --end-time "$end" \
      --wind-dt 1 2> "$out/$name.transient.log"
    grep -o "done in [0-9.e+-]* s" "$copy/logs/solve.log" | tail -1 | cut -d' ' -f3 > "$copy/.transient"
    "$bin/autogdm" run "$copy" 2>> "$out/$name.transient.log"
  fi
  steady_s=$(grep -o "done in [0-9.e+-]* s" "$env/logs/solve.log" | tail -1 | cut -d' ' -f3)
  echo "$name,$steady_s,$(cat "$copy/.transient")" >> "$out/times.csv"
done
for set in steady transient; do
  "$bin/autogdm" bench --dataset "$out/$set" --controller sniffy-bug:evolved \
    --controller surge-cast --controller random-walker --repeats 20 --rules swarmulator \
    --agents 3 --run-length 100 --out "$out/report-$set" --quiet > /dev/null || [ $? -eq 3 ]
  /usr/bin/python3 scripts/autogdm_2021/env_stats.py source "$out/$set"/env-* > "$out/stats-$set.json"
done
/usr/bin/python3 - "$out" << 'PY'
import csv, json, sys
import h5py, hdf5plugin  # noqa: F401
import numpy as np
sys.path.insert(0, "scripts")
from wilson import wilson
out = sys.argv[1]
times = {r["environment"]: r for r in csv.DictReader(open(f"{out}/times.csv"))}
stats = {s: {r["environment"]: r for r in json.load(open(f"{out}/stats-{s}.json"))["environments"]}
         for s in ("steady", "transient")}
print("| environment | steady solve [s] | transient solve [s] | mean transient wind vs steady (RMS diff / steady RMS) | peak ppm steady / transient | area over 1 ppm steady / transient [m^2] |")
print("|---|---|---|---|---|---|")
for name in sorted(times):
    diffs = []
    with h5py.File(f"{out}/steady/{name}/wind.h5") as s, h5py.File(f"{out}/transient/{name}/wind.h5") as t:
        z = s["z"][:]
        with h5py.File(f"{out}/steady/{name}/gas.h5") as g:
            src = g["source_positions"][0][2]
        k = int(np.clip(np.floor(src / (z[1] - z[0]) + 1e-9), 0, len(z) - 1))
        free = s["occupancy"][k] == 0
        ws = s["wind"][0, k][free]
        wt = t["wind"][:, k].mean(axis=0)[free]
        rel = np.sqrt(((wt - ws) ** 2).sum(-1).mean()) / np.sqrt((ws ** 2).sum(-1).mean())
    a, b = stats["steady"][name], stats["transient"][name]
    st = times[name]["steady_solve_s"]
    st = f"{float(st):.1f}" if st else "?"
    print(f"| {name} | {st} | {float(times[name]['transient_solve_s']):.1f} | {rel:.2f} | "
          f"{a['peak_ppm']:.0f} / {b['peak_ppm']:.0f} | {a['plume_m2']:.1f} / {b['plume_m2']:.1f} |")
print()
print("| set | " + " | ".join(["sniffy-bug:evolved", "surge-cast", "random-walker"]) + " |")
print("|---|---|---|---|")
for s in ("steady", "transient"):
    runs = {}
    for r in csv.DictReader(open(f"{out}/report-{s}/runs.csv")):
        if r["agent"] == "0":
            runs.setdefault(r["controller"], []).append(int(r["run_success"]))
    cells = []
    for c in ("sniffy-bug:evolved", "surge-cast", "random-walker"):
        p, lo, hi = wilson(sum(runs[c]), len(runs[c]))
        cells.append(f"{p:.0f} [{lo:.0f}, {hi:.0f}]")
    print(f"| {s} | " + " | ".join(cells) + " |")
PY
