#!/usr/bin/env bash
# The leaderboard figures quoted in README.md and docs/benchmark.md: every built-in scored on a
# suite's held-out test split (and its dev split, shown beside), from a clean checkout:
#
#   bash scripts/suite_figures.sh [SUITE] [TEST_SEED] [OUT]     (defaults: hard 7 suite-figures)
#
# The first run builds the suite's dev and test datasets (autogdm dataset build, real OpenFOAM;
# `hard`: 20 + 10 environments, about 40 + 20 min on a 2-core machine, kept in
# ~/.cache/autogdm/suites for later runs); scoring takes under a minute. Prints the leaderboard
# (ranked on the test split) and writes the whole report, dev/ included, into OUT.
set -euo pipefail
cd "$(dirname "$0")/.."
suite=${1:-hard}
seed=${2:-7}
out=${3:-suite-figures}
# This checkout's build when there is one (bash scripts/setup.sh makes it), else the installed tool.
autogdm=build/bin/autogdm
[ -x "$autogdm" ] || autogdm=autogdm
controllers=(sniffy-bug:evolved sniffy-bug-prose:evolved pso ecoli random-walker dung-beetle
             surge-cast gradient surge-map)
args=()
for c in "${controllers[@]}"; do args+=(--controller "$c"); done
started=$(date +%s)
"$autogdm" bench --suite "$suite" --test-seed "$seed" "${args[@]}" --out "$out" > /dev/null
echo "# $suite, test split seed $seed ($(date -u +%F), $(( $(date +%s) - started )) s including any dataset build)"
cat "$out/leaderboard.md"
