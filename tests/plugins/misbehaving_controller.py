#!/usr/bin/env python3
"""An exec: controller that misbehaves on purpose: python3 misbehaving_controller.py MODE.

MODE: garbage (prints non-JSON), hang (stops answering), exit (exits mid-run), short (too few
commands), silent (never answers the begin message), escape (flies well but starts a process
that leaves its process group and session and would sleep for ten minutes)."""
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
            subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)", "escaped-sleeper"],
                             start_new_session=True, stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if mode == "silent":
            time.sleep(3600)
        print(json.dumps({"type": "ready"}), flush=True)
        continue
    if message["type"] != "step":
        break
    steps += 1
    agents = len(message["agents"])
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
