#!/usr/bin/env bash
# A generated autogdm-2021 set beside AutoGDM's ten published complex environments: builds COUNT
# environments with datasets/presets/autogdm-2021.yaml (AutoGDM's settings, each with its source),
# the same with GADEN's preprocessing of the wind (solve --resample gaden: cells without a CFD
# point left still, as AutoGDM's published winds are), imports the published ten from a
# Duisterhof/swarmulator clone, and prints for each set the statistics of env_stats.py (at the
# source's height and at the floor layer; AutoGDM's frames hold one layer) and the success of
# sniffy-bug:evolved, sniffy-bug:manual and the random walker under the paper's protocol (68 s,
# REPEATS runs an environment) with 95 % Wilson intervals.
#
#   bash scripts/autogdm_2021/compare.sh PATH/TO/swarmulator OUT [COUNT (10)] [SEED (2021)] [REPEATS (60)]
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$1
out=$2
count=${3:-10}
seed=${4:-2021}
repeats=${5:-60}
bin=${AUTOGDM_BIN:-build/bin}
here=scripts/autogdm_2021
mkdir -p "$out"
"$bin/autogdm" dataset build --out "$out/generated" --count "$count" --seed "$seed" \
  --config datasets/presets/autogdm-2021.yaml
# GADEN's resampling of the same flows, then the same dispersion.
rm -rf "$out/generated-gaden"
mkdir -p "$out/generated-gaden"
for env in "$out"/generated/env-*; do
  [ -f "$env/gas.h5" ] || continue
  copy="$out/generated-gaden/$(basename "$env")"
  cp -r "$env" "$copy"
  "$bin/autogdm" solve "$copy" --export-only --resample gaden 2> /dev/null
  "$bin/autogdm" disperse "$copy" --config datasets/presets/autogdm-2021.yaml 2> /dev/null
done
AUTOGDM_BIN="$bin" bash scripts/autogdm_published.sh "$repo" "$out/published" "$repeats" > /dev/null
published="$out/published/data/envs"

score() {  # DATASET OUT [OPTIONS...]
  local data=$1 report=$2
  shift 2
  "$bin/autogdm" bench --dataset "$data" --controller sniffy-bug:evolved \
    --controller sniffy-bug:manual --controller random-walker --repeats "$repeats" \
    --run-length 68 --rules swarmulator --agents 3 --out "$report" --quiet "$@" > /dev/null
}
score "$published" "$out/report-published"
score "$out/generated" "$out/report-generated"
score "$out/generated" "$out/report-generated-floor" --flight-height 0.05
score "$out/generated-gaden" "$out/report-generated-gaden"
score "$out/generated-gaden" "$out/report-generated-gaden-floor" --flight-height 0.05
for layer in source floor; do
  /usr/bin/python3 "$here/env_stats.py" "$layer" "$out"/generated/env-* > "$out/stats-generated-$layer.json"
  /usr/bin/python3 "$here/env_stats.py" "$layer" "$out"/generated-gaden/env-* > "$out/stats-generated-gaden-$layer.json"
done
/usr/bin/python3 "$here/env_stats.py" source "$published"/rand_env_* > "$out/stats-published.json"
/usr/bin/python3 "$here/summarize.py" "$out"
