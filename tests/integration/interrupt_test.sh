#!/usr/bin/env bash
# Ctrl-C (SIGINT) while `solve` and `disperse` run over a finished environment: the previous
# complete wind.h5, cfd/ and gas.h5 must stay as they were. Interrupts solve at several moments
# (meshing, solving) and disperse mid-run; a run that ended before its signal is not counted.
set -euo pipefail
bin=$1
work=$(mktemp -d /tmp/autogdm-interrupt-XXXXXX)
trap 'rm -rf "$work"' EXIT
env=$work/env
"$bin/autogdm" envgen --out "$env" --size 4x3 --rooms 1 --boxes 1 --short-walls 0 --seed 3 2> /dev/null
"$bin/autogdm" stl "$env" 2> /dev/null
"$bin/autogdm" case "$env" --inlet wall_3 --outlet wall_1 --inlet-speed 0.8 2> /dev/null
"$bin/autogdm" solve "$env" 2> /dev/null
"$bin/autogdm" disperse "$env" --sim-time 10 2> /dev/null
fingerprint() {
  (cd "$env" && sha256sum wind.h5 gas.h5 && find cfd -type f | sort | xargs sha256sum) | sha256sum
}
before=$(fingerprint)
interrupted=0
set -m  # background jobs in their own process group, SIGINT not ignored: as at a terminal
# interrupt DELAY COMMAND...: SIGINT to the command's process group after DELAY seconds, as
# Ctrl-C does. Counted when the command did not finish (a run that succeeded first may replace
# the outputs: they become the new reference).
interrupt() {
  local delay=$1
  shift
  "$@" > /dev/null 2>&1 &
  local pid=$!
  sleep "$delay"
  kill -INT -- "-$pid" 2> /dev/null || true
  local rc=0
  wait "$pid" || rc=$?
  sleep 0.5  # OpenFOAM children die with their parent (PR_SET_PDEATHSIG)
  if [ "$rc" -eq 0 ]; then
    echo "finished before ${delay} s (not counted): $*"
    before=$(fingerprint)
    return
  fi
  interrupted=$((interrupted + 1))
  echo "interrupted after ${delay} s (exit $rc): $*"
  if [ "$(fingerprint)" != "$before" ]; then
    echo "FAIL: the previous outputs changed after interrupting '$*' at ${delay} s" >&2
    exit 1
  fi
}
for delay in 0.5 1.5 3 5; do
  interrupt "$delay" "$bin/autogdm" solve "$env"
done
interrupt 0.5 "$bin/autogdm" disperse "$env" --sim-time 600 --filaments-per-s 500
if [ "$interrupted" -lt 3 ]; then
  echo "FAIL: only $interrupted of 5 runs were still running when interrupted" >&2
  exit 1
fi
test -f "$env/wind.h5" && test -f "$env/gas.h5" && test -d "$env/cfd"
# The interrupted disperse removed its gas.h5.tmp-PID on the signal itself.
if ls "$env" | grep -q '\.tmp-'; then
  echo "FAIL: an interrupted run left its temporaries: $(ls "$env" | grep '\.tmp-')" >&2
  exit 1
fi
# One left by a process that could not clean up (SIGKILL, a crash) is swept by the next run.
sh -c 'exit 0' &
dead=$!
wait "$dead"
echo "half a file" > "$env/gas.h5.tmp-$dead"
"$bin/autogdm" disperse "$env" --sim-time 5 2> /dev/null
if ls "$env" | grep -q '\.tmp-'; then
  echo "FAIL: temporaries of killed runs are still there: $(ls "$env" | grep '\.tmp-')" >&2
  exit 1
fi
echo "interrupt: previous outputs kept through $interrupted interrupted runs"
