#!/usr/bin/env bash
# Wall time of `autogdm case` + `autogdm solve` on a fixed set of 10 x 10 m environments, for one
# or more sets of case options, the series interleaved environment by environment (so a slow spell
# of a shared machine hits every series alike).
#
#   scripts/solve_study/timing.sh OUT "NAME:CASE OPTIONS" ["NAME:CASE OPTIONS" ...]
#   python3 scripts/solve_study/summarize.py OUT/times.csv
#
# Environments: presets $PRESETS (classic cluttered office) x envgen seeds $SEEDS (1400-1409),
# case seed = envgen seed, every other option default. Rows go to OUT/times.csv (series, preset,
# seed, seconds, outcome, CFD cells, iterations); a rerun skips the rows already there. Each
# environment's OpenFOAM folders are removed after its row, status.json and the logs kept.
# Uses the `autogdm` on PATH. Example (docs/solve.md, 2026-12-22):
#   scripts/solve_study/timing.sh /tmp/t "default:" "cbl2:--cells-between-levels 2"
set -u
out=$1; shift
seeds=${SEEDS:-$(seq 1400 1409)}
presets=${PRESETS:-classic cluttered office}
mkdir -p "$out"
[ -f "$out/times.csv" ] || echo "series,preset,seed,seconds,outcome,cells,iterations" > "$out/times.csv"
for s in $seeds; do
  for p in $presets; do
    e=$out/env-$p-$s
    if [ ! -f "$e/flow_volume.stl" ]; then
      rm -rf "$e"
      autogdm envgen --out "$e" --preset "$p" --seed "$s" > /dev/null 2>&1
      autogdm stl "$e" > /dev/null 2>&1
    fi
    for spec in "$@"; do
      name=${spec%%:*}; opts=${spec#*:}
      d=$out/$name-$p-$s
      grep -q "^$name,$p,$s," "$out/times.csv" && continue
      rm -rf "$d"; cp -r "$e" "$d"
      t0=$(date +%s.%N)
      # shellcheck disable=SC2086  # the options are words
      autogdm case "$d" --seed "$s" $opts > "$d.log" 2>&1 && autogdm solve "$d" >> "$d.log" 2>&1
      t1=$(date +%s.%N)
      info=$(python3 -c "
import json
try:
    a = json.load(open('$d/status.json'))['attempts'][-1]
    print(a.get('outcome', '?'), a.get('cfd_cells', '?'), a.get('iterations', '?'), sep=',')
except Exception:
    print('failed,?,?')")
      echo "$name,$p,$s,$(echo "$t1 - $t0" | bc),$info" >> "$out/times.csv"
      rm -rf "$d/cfd" "$d/case" "$d/cfd.new"
    done
  done
done
