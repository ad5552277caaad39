#!/usr/bin/env python3
"""An autogdm bench controller in Python, speaking the exec: protocol (docs/controller-protocol.md).

Run it with
    autogdm bench --dataset DIR --controller exec:"python3 examples/controllers/upwind_ecoli.py" --out R

Strategy (per agent): until it smells gas, straight legs in random directions that the lasers show
to be free; once a reading passes the threshold, an E. coli walk biased upwind: every second it
compares readings, keeps its heading while they rise and otherwise picks a new one within 60
degrees of upwind (any direction without an anemometer). Walls and other agents push it away.

Only the standard library: one JSON object per line on stdin, one answer per line on stdout.
Anything for humans goes to stderr (the runner keeps it in the report's logs/ folder).
"""
import json
import math
import random
import sys

THRESHOLD_PPM = 1.0
CLEARANCE_M = 0.7
COMPARE_EVERY_S = 1.0
LASER_DIRECTIONS = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]  # body +x, +y, -x, -y


def nearest_laser(dx, dy):
    return int(round(math.atan2(dy, dx) / (math.pi / 2))) % 4


class Agent:
    def __init__(self, rng):
        self.rng = rng
        self.direction = None
        self.last_compare = -1e9
        self.last_gas = 0.0

    def random_free_direction(self, lasers, spread_around=None, spread=math.pi):
        for _ in range(12):
            base = spread_around if spread_around is not None else 0.0
            angle = base + self.rng.uniform(-spread, spread)
            d = (math.cos(angle), math.sin(angle))
            if lasers[nearest_laser(*d)] >= CLEARANCE_M + 0.3:
                return d
        k = max(range(4), key=lambda i: lasers[i])
        return LASER_DIRECTIONS[k]

    def command(self, obs, t, speed):
        lasers = obs["laser"]
        wind = obs["wind"]
        upwind = None
        if wind is not None and math.hypot(wind[0], wind[1]) > 1e-3:
            upwind = math.atan2(-wind[1], -wind[0])
        smelling = obs["gas"] > THRESHOLD_PPM
        if self.direction is None:
            self.direction = self.random_free_direction(lasers)
        if t - self.last_compare >= COMPARE_EVERY_S:
            if smelling and obs["gas"] <= self.last_gas:
                self.direction = self.random_free_direction(lasers, upwind, math.pi / 3 if upwind is not None else math.pi)
            self.last_gas = obs["gas"]
            self.last_compare = t
        if lasers[nearest_laser(*self.direction)] < CLEARANCE_M:
            self.direction = self.random_free_direction(lasers)
        # Head on, pushed away from walls closer than 0.6 m and agents closer than 1 m.
        vx, vy = self.direction[0] * speed, self.direction[1] * speed
        for k, reading in enumerate(lasers):
            if reading < 0.6:
                vx -= LASER_DIRECTIONS[k][0] * 5 * (0.6 - reading)
                vy -= LASER_DIRECTIONS[k][1] * 5 * (0.6 - reading)
        for n in obs["neighbours"]:
            ax, ay = obs["x"] - n["x"], obs["y"] - n["y"]
            d = math.hypot(ax, ay)
            if 1e-9 < d < 1.0:
                vx += ax / d * 5 * (1.0 - d)
                vy += ay / d * 5 * (1.0 - d)
        norm = math.hypot(vx, vy)
        if norm > 1e-9:
            vx, vy = vx / norm * speed, vy / norm * speed
        return [vx, vy]


def main():
    agents = []
    speed = 0.5
    for line in sys.stdin:
        message = json.loads(line)
        kind = message.get("type")
        if kind == "begin":
            speed = message["speed"]
            agents = [Agent(random.Random(message["seed"] * 1000 + a)) for a in range(message["agents"])]
            print(json.dumps({"type": "ready", "name": "upwind-ecoli"}), flush=True)
        elif kind == "step":
            commands = [[0.0, 0.0] if obs["crashed"] else agents[obs["id"]].command(obs, message["t"], speed)
                        for obs in message["agents"]]
            print(json.dumps({"commands": commands}), flush=True)
        elif kind == "end":
            break


if __name__ == "__main__":
    main()
