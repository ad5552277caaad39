#!/usr/bin/env bash
# Issue 18 item 4: disk full while disperse writes gas.h5. Expected: a clear message naming the
# file and "No space left on device", exit status 1 (not a crash at exit), no temporary left, and
# an earlier complete gas.h5 kept. Needs root to mount a small tmpfs; 77 (skipped) otherwise.
# Usage: disk_full_test.sh BIN_DIR PYTHON_PACKAGE_DIR
set -uo pipefail
bin=$1
package=$2
work=$(mktemp -d)
mnt="$work/small"
mkdir -p "$mnt"
cleanup() {
  umount "$mnt" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
if [ "$(id -u)" -ne 0 ] || ! mount -t tmpfs -o size=600k tmpfs "$mnt" 2>/dev/null; then
  echo "skipped: mounting a small tmpfs needs root (and a kernel that allows it here)"
  exit 77
fi
fail() {
  echo "FAIL: $*"
  exit 1
}
# A known wind field (the synthetic room) on the small disk, and a complete gas.h5 made before.
PYTHONPATH="$package" /usr/bin/python3 -c "import autogdm, sys; autogdm.synthetic_environment(sys.argv[1], frames=2)" \
  "$mnt/e" || fail "could not write the synthetic environment"
rm -f "$mnt/e/gas.h5" "$mnt/e/gas.xdmf"
"$bin/autogdm" disperse "$mnt/e" --sim-time 2 >"$work/first.log" 2>&1 || fail "a short disperse failed: $(tail -3 "$work/first.log")"
before=$(sha256sum "$mnt/e/gas.h5" | cut -d' ' -f1)
# The same with 60 s of frames does not fit.
"$bin/autogdm" disperse "$mnt/e" --sim-time 60 >"$work/full.log" 2>&1
status=$?
[ "$status" -eq 1 ] || fail "exit status $status, expected 1: $(tail -5 "$work/full.log")"
grep -q "autogdm-disperse: error: $mnt/e/gas.h5" "$work/full.log" || fail "the message does not name gas.h5: $(tail -5 "$work/full.log")"
grep -q "No space left on device" "$work/full.log" || fail "the message does not say the disk is full"
ls "$mnt/e" | grep -q 'tmp-' && fail "a temporary was left: $(ls "$mnt/e")"
after=$(sha256sum "$mnt/e/gas.h5" | cut -d' ' -f1)
[ "$before" = "$after" ] || fail "the earlier complete gas.h5 was not kept"
echo "ok: disk full gives exit 1 with the reason, keeps the earlier gas.h5, leaves no temporary"
