#!/usr/bin/env bash
# `autogdm bench --suite`: the first run builds the suite's dataset and scores, the second reuses
# it; a protocol option on the command line, a suite file with an unknown key and a dataset that
# cannot be built each fail with a clear message and write no report.
set -euo pipefail
bin=$1
source_dir=$2
work=$(mktemp -d /tmp/autogdm-suite-XXXXXX)
trap 'rm -rf "$work"' EXIT
suite=$source_dir/tests/fixtures/suites/tiny-test.yaml
bench() { "$bin/autogdm" bench --suite-dir "$work/suites" --quiet "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

start=$(date +%s)
bench --suite "$suite" --suite-jobs 2 --controller random-walker --out "$work/r1" > /dev/null
grep -q "Suite: tiny-test version 1" "$work/r1/summary.md" || fail "the report does not name the suite"
grep -q "gas sensor mox" "$work/r1/summary.md" || fail "the report does not name the sensor"
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
assert json.load(open(w + "/suites/tiny-test-v1/manifest.json"))["done"] == 2
s = json.load(open(w + "/r1/summary.json"))
assert s["options"]["suite"]["version"] == 1 and s["options"]["run_length"] == 20, s["options"]
PY
echo "first run (build + score): $(( $(date +%s) - start )) s"
start=$(date +%s)
bench --suite "$suite" --controller random-walker --out "$work/r2" 2> "$work/r2.err" > /dev/null
took=$(( $(date +%s) - start ))
echo "second run (reuse): $took s"
[ "$took" -lt 20 ] || fail "the second run took $took s: it rebuilt the dataset"
cmp -s "$work/r1/runs.csv" "$work/r2/runs.csv" || fail "the same suite gave different runs"

expect_error() {  # expect_error TEXT ARGS...: fails with TEXT on stderr, no report folder
  local text=$1
  shift
  if bench --controller random-walker "$@" --out "$work/bad" 2> "$work/bad.err" > /dev/null; then
    fail "accepted: $*"
  fi
  grep -qF -- "$text" "$work/bad.err" || { cat "$work/bad.err" >&2; fail "no '$text' for: $*"; }
  [ ! -e "$work/bad" ] || fail "a report was written for: $*"
}
expect_error "--run-length is fixed by suite tiny-test version 1" --suite "$suite" --run-length 50
sed 's/^protocol:/protocl:/' "$suite" > "$work/typo.yaml"
expect_error "$work/typo.yaml: unknown key 'protocl'" --suite "$work/typo.yaml"
sed 's/^  count: 2/  count: 1\n  preset: nonexistent/' "$suite" | sed 's/^suite: tiny-test/suite: broken/' > "$work/broken.yaml"
expect_error "suite broken: its dataset in" --suite "$work/broken.yaml"
expect_error "no suite 'no-such-suite'" --suite no-such-suite

# Leaderboards: each suite report has one; reports of the same suite version merge into one.
grep -q "^| 1 | random-walker |" "$work/r1/leaderboard.md" || fail "no leaderboard in r1"
test -s "$work/r1/leaderboard.png"
bench --suite "$suite" --controller ecoli --controller sb=sniffy-bug:evolved --out "$work/r3" > /dev/null
"$bin/autogdm" bench merge "$work/r1" "$work/r3" --out "$work/board" 2> /dev/null
for label in random-walker ecoli sb; do
  grep -q "| $label |" "$work/board/leaderboard.md" || fail "$label missing from the merged board"
done
grep -q "Suite tiny-test version 1" "$work/board/leaderboard.md" || fail "the board does not name the suite"
test -s "$work/board/leaderboard.png" && test -s "$work/board/runs.csv"
merge_error() {  # merge_error REPORTS...: refused (the message in merge.err), nothing written
  if "$bin/autogdm" bench merge "$@" --out "$work/bad-board" 2> "$work/merge.err"; then
    fail "merge accepted: $*"
  fi
  [ ! -e "$work/bad-board" ] || fail "merge wrote a board for: $*"
}
merge_error "$work/r1" "$work/r2"
grep -qF "controller random-walker is in more than one report" "$work/merge.err" || fail "no label clash message"
cp -r "$work/r3" "$work/r4"
python3 - "$work/r4/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["options"]["suite"]["version"] = 2
json.dump(s, open(sys.argv[1], "w"))
PY
merge_error "$work/r1" "$work/r4"
grep -qF "version 2" "$work/merge.err" && grep -qF "do not compare" "$work/merge.err" || fail "no version message: $(cat "$work/merge.err")"
# A plug-in that ran unconfined (--lib-isolation none) gets no leaderboard place unless the user
# says so (--allow-trusted), and then is marked; merge refuses its report likewise.
spiral="lib:$bin/../examples/libspiral_controller.so"
if bench --suite "$suite" --controller "$spiral" --lib-isolation none --out "$work/r5" > /dev/null 2> "$work/r5.err"; then
  fail "an unconfined plug-in got a leaderboard"
fi
grep -qF "no leaderboard: lib:libspiral_controller: lib: loaded into bench (--lib-isolation none)" "$work/r5.err" || fail "no trusted message: $(cat "$work/r5.err")"
[ -s "$work/r5/summary.json" ] && [ ! -e "$work/r5/leaderboard.md" ] || fail "r5: report without leaderboard expected"
bench --suite "$suite" --controller "$spiral" --lib-isolation none --allow-trusted --out "$work/r5" > /dev/null
grep -qF "(trusted: lib: loaded into bench" "$work/r5/leaderboard.md" || fail "the trusted row is not marked"
merge_error "$work/r1" "$work/r5"
grep -qF "was not confined" "$work/merge.err" || fail "merge took an unconfined report: $(cat "$work/merge.err")"
"$bin/autogdm" bench merge "$work/r1" "$work/r5" --allow-trusted --out "$work/board2" 2> /dev/null
grep -qF "(trusted: " "$work/board2/leaderboard.md" || fail "the merged board does not mark it"
# Held-out evaluation: --test-seed N builds and scores a test split (dataset seed N), the dev split
# in dev/, the leaderboard ranked on test with dev beside; the dev seed itself is refused.
bench --suite "$suite" --test-seed 9 --controller random-walker --controller surge-cast --out "$work/t9" > /dev/null
grep -qF "test split drawn from seed 9" "$work/t9/leaderboard.md" || fail "the test board does not name its split"
grep -qF "dev success [%]" "$work/t9/leaderboard.md" || fail "the test board shows no dev column"
[ -s "$work/t9/dev/summary.json" ] && [ -d "$work/suites/tiny-test-v1-test-9" ] || fail "no dev/ report or test split folder"
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
t = json.load(open(w + "/t9/summary.json"))["options"]["suite"]
d = json.load(open(w + "/t9/dev/summary.json"))["options"]["suite"]
assert t["split"] == "test" and t["test_seed"] == 9 and t["dataset"].endswith("tiny-test-v1-test-9"), t
assert d["split"] == "dev" and d["dataset"].endswith("tiny-test-v1"), d
names = lambda r: [e["gas_sha256"] for e in json.load(open(r + "/summary.json"))["environments"]]
assert not set(names(w + "/t9")) & set(names(w + "/t9/dev")), "test and dev share an environment"
PY
expect_error "is the seed of suite tiny-test's dev split" --suite "$suite" --test-seed 5
expect_error "--test-seed draws a suite's test split: it needs --suite" --dataset "$work/suites/tiny-test-v1" --test-seed 3
merge_error "$work/r1" "$work/t9"
grep -qF "scored different splits" "$work/merge.err" || fail "merge mixed splits: $(cat "$work/merge.err")"
bench --suite "$suite" --test-seed 9 --controller ecoli --out "$work/t9b" > /dev/null
"$bin/autogdm" bench merge "$work/t9" "$work/t9b" --out "$work/board3" 2> /dev/null
grep -qF "| ecoli |" "$work/board3/leaderboard.md" && grep -qF "dev success" "$work/board3/leaderboard.md" || fail "merged test board"
# Published data: the dev split as autogdm dataset publish archives it, scored with --suite-data
# in a fresh suite folder (nothing built there), gives the same runs.csv as the local build; data
# of another recipe are refused.
"$bin/autogdm" dataset publish "$work/suites/tiny-test-v1" --out "$work/pub" 2> /dev/null
"$bin/autogdm" bench --quiet --suite-dir "$work/fresh" --suite "$suite" --suite-data "$work/pub/tiny-test-v1.tar.zst" --controller random-walker --out "$work/r7" > /dev/null
cmp -s "$work/r1/runs.csv" "$work/r7/runs.csv" || fail "the published archive gave other runs than the local build"
[ ! -e "$work/fresh/tiny-test-v1" ] && [ -s "$work/fresh/tiny-test-v1-published/manifest.json" ] || fail "the archive was not used as it is"
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
a = json.load(open(w + "/r1/summary.json"))["options"]["suite"]["data"]["arrays_sha256"]
b = json.load(open(w + "/r7/summary.json"))["options"]["suite"]["data"]["arrays_sha256"]
assert a == b and len(a) == 64, (a, b)
PY
expect_error "not suite tiny-test version 1's dev split (its seed differs" --suite "$suite" --suite-data "$work/suites/tiny-test-v1-test-9"
expect_error "--suite-data is a suite's data: it needs --suite" --dataset "$work/suites/tiny-test-v1" --suite-data "$work/pub/tiny-test-v1.tar.zst"
echo "suite: built, reused, refused what it must, and merged into one leaderboard"
