#!/usr/bin/env bash
# AutoGDM's ten published complex environments (Duisterhof/swarmulator,
# conf/environments/complex_envs/rand_env_1..10; public data without a licence, so fetched by the
# user and never copied into this repository) imported with `autogdm import swarmulator` and
# scored under the Sniffy Bug paper's protocol (swarmulator rules, 3 agents, 68 s): sniffy-bug
# with the paper's evolved parameters, surge-cast and the random walker, REPEATS runs each
# (default 60). Prints a table of success per environment with 95 % Wilson intervals, and the
# same for the code's stretched gas lookup (--gas-grid swarmulator).
#
#   git clone https://github.com/Duisterhof/swarmulator   (or any copy of it)
#   bash scripts/autogdm_published.sh PATH/TO/swarmulator OUT [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$1
out=$2
repeats=${3:-60}
bin=${AUTOGDM_BIN:-build/bin}
envs="$repo/conf/environments/complex_envs"
[ -d "$envs/rand_env_1" ] || { echo "no $envs/rand_env_1: give the swarmulator repository" >&2; exit 1; }
mkdir -p "$out"
for grid in data swarmulator; do
  for k in $(seq 1 10); do
    "$bin/autogdm" import swarmulator "$envs/rand_env_$k" --out "$out/$grid/envs/rand_env_$k" \
      --gas-grid "$grid" --force 2>> "$out/import.log"
  done
  "$bin/autogdm" bench --dataset "$out/$grid/envs" --controller sniffy-bug:evolved \
    --controller surge-cast --controller random-walker --repeats "$repeats" --run-length 68 \
    --rules swarmulator --agents 3 --out "$out/$grid/report" --quiet > /dev/null
done
/usr/bin/python3 - "$out" << 'EOF'
import csv, sys
sys.path.insert(0, "scripts")
from wilson import wilson
out = sys.argv[1]
for grid in ("data", "swarmulator"):
    runs = {}
    with open(f"{out}/{grid}/report/runs.csv") as f:
        for row in csv.DictReader(f):
            if row["agent"] != "0":
                continue
            key = (row["environment"], row["controller"])
            runs.setdefault(key, []).append(int(row["run_success"]))
    controllers = ["sniffy-bug:evolved", "surge-cast", "random-walker"]
    envs = sorted({e for e, _ in runs}, key=lambda e: int(e.rsplit("_", 1)[1]))
    print(f"\n--gas-grid {grid}: success [%] with 95 % Wilson intervals, "
          f"{len(runs[(envs[0], controllers[0])])} runs each\n")
    print("| environment | " + " | ".join(controllers) + " |")
    print("|---|" + "---|" * len(controllers))
    totals = {c: [0, 0] for c in controllers}
    for e in envs:
        cells = []
        for c in controllers:
            r = runs[(e, c)]
            totals[c][0] += sum(r)
            totals[c][1] += len(r)
            p, lo, hi = wilson(sum(r), len(r))
            cells.append(f"{p:.0f} [{lo:.0f}, {hi:.0f}]")
        print(f"| {e} | " + " | ".join(cells) + " |")
    cells = []
    for c in controllers:
        p, lo, hi = wilson(*totals[c])
        cells.append(f"{p:.1f} [{lo:.1f}, {hi:.1f}]")
    print("| all ten | " + " | ".join(cells) + " |")
EOF
