#!/usr/bin/env python3
"""An exec: controller that games a benchmark which leaves failed runs out of its scores:
python3 sore_loser.py honest|sore UPWIND_ECOLI.py. It flies that example's strategy
(examples/controllers/upwind_ecoli.py, named on the command line so that the confinement lets it
be read); in
its last step, `sore` answers NaN (a failed run) whenever it judges the run lost, that is when no
agent has read more than 5 ppm. `honest` always answers. Every run counts, so the sore loser
scores no higher than the honest one."""
import importlib.util
import json
import math
import random
import sys

spec = importlib.util.spec_from_file_location("upwind_ecoli", sys.argv[2])
ecoli = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ecoli)

sore = sys.argv[1] == "sore"
agents, speed, run_length, dt, best = [], 0.5, 0.0, 0.1, 0.0
for line in sys.stdin:
    message = json.loads(line)
    kind = message.get("type")
    if kind == "begin":
        speed, run_length, dt = message["speed"], message["run_length"], message["dt"]
        agents = [ecoli.Agent(random.Random(message["seed"] * 1000 + a))
                  for a in range(message["agents"])]
        best = 0.0
        print(json.dumps({"type": "ready"}), flush=True)
    elif kind == "step":
        best = max([best] + [obs["gas"] for obs in message["agents"]])
        commands = [[0.0, 0.0] if obs["crashed"] else
                    agents[obs["id"]].command(obs, message["t"], speed)
                    for obs in message["agents"]]
        if sore and message["t"] + 1.5 * dt >= run_length and best <= 5.0:
            print('{"commands": [[NaN, NaN]' + ', [NaN, NaN]' * (len(commands) - 1) + ']}',
                  flush=True)
            continue
        print(json.dumps({"commands": commands}), flush=True)
    elif kind == "end":
        break
