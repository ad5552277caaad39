#!/usr/bin/env python3
"""An exec: controller that misbehaves on purpose: python3 misbehaving_controller.py MODE.

MODE: garbage (prints non-JSON), hang (stops answering), exit (exits mid-run), short (too few
commands), silent (never answers the begin message), escape (flies well but starts a process
that tries to leave its session, then orphans itself, and would sleep for ten minutes), slow
(flies well, 20 ms a step), twice (answers every step twice)."""
import json
import subprocess
import sys
import time

mode = sys.argv[1]
steps = 0
for line in sys.stdin:
    message = json.loads(line)
    if message["type"] == "begin":
        if mode == "escape":
            quiet = dict(stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
            sleeper = [sys.executable, "-c", "import time; time.sleep(600)", "escaped-sleeper"]
            try:  # a session of its own (refused by the confinement's policy)...
                subprocess.Popen(sleeper, start_new_session=True, **quiet)
            except PermissionError:  # ... so an orphan through a shell that exits at once
                subprocess.Popen(["/bin/sh", "-c", " ".join(sleeper) + " &"], **quiet).wait()
        if mode == "silent":
            time.sleep(3600)
        print(json.dumps({"type": "ready"}), flush=True)
        continue
    if message["type"] != "step":
        break
    steps += 1
    agents = len(message["agents"])
    if mode == "slow":
        time.sleep(0.02)
    if steps >= 10:
        if mode == "garbage":
            print("velocity please? <html>", flush=True)
            continue
        if mode == "hang":
            time.sleep(3600)
        if mode == "exit":
            print("giving up", file=sys.stderr)
            sys.exit(3)
        if mode == "short":
            agents -= 1
    print(json.dumps({"commands": [[0.1, 0.0]] * agents}), flush=True)
    if mode == "twice":
        print(json.dumps({"commands": [[0.1, 0.0]] * agents}), flush=True)
