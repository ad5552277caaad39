"""The `ecoli` built-in (benchmark/controllers/ecoli.cpp) written in Python, step for step, as a
py: controller: `autogdm bench --controller py:examples/python/ecoli_controller.py`.

It gives the same runs as the built-in (tests/python/test_bench.py checks runs.csv), which shows
that a py: controller sees exactly what a built-in sees. To get the same numbers it draws from
autogdm.Rng seeded as the built-ins seed their agents, and computes lengths with C's hypot.

E. coli: the biased random walk of bacterial chemotaxis (Russell et al., RAS 2003): keep going
while the reading rises, tumble to a random new direction when it does not.
"""
import math
from math import atan2, copysign, cos, floor, pi, sin

import autogdm

LASERS = ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))  # body +x, +y, -x, -y
HALF_PI = pi / 2
TWO_PI = 2 * pi
norm = autogdm.hypot  # the built-ins' vector length (math.hypot may differ in the last bit)


def nearest_laser(x, y):
    v = atan2(y, x) / HALF_PI
    return int(copysign(floor(abs(v) + 0.5), v)) % 4  # C's lround: halves away from zero


def random_free_direction(lasers, rng, clearance):
    for _ in range(12):
        a = rng.uniform(0, TWO_PI)
        d = (cos(a), sin(a))
        if lasers[nearest_laser(*d)] >= clearance:
            return d
    best = 0
    for k in range(1, 4):
        if lasers[k] > lasers[best]:
            best = k
    return LASERS[best]


def steer(position, lasers, neighbours, heading, speed):
    """Head along `heading` (the direction scaled to `speed`), pushed off walls nearer than 0.6 m
    and agents nearer than 1 m, at `speed` (steering.hpp's steer)."""
    px = py = 0.0
    if min(lasers) < 0.6:
        for k in range(4):
            if lasers[k] < 0.6:
                s = 5.0 * (0.6 - lasers[k])
                px -= LASERS[k][0] * s
                py -= LASERS[k][1] * s
    x0, y0 = position
    for _, nx, ny, _ in neighbours:
        ax, ay = x0 - nx, y0 - ny
        d = norm(ax, ay)
        if 1e-9 < d < 1.0:
            s = 5.0 * (1.0 - d) / d
            px += ax * s
            py += ay * s
    x, y = heading[0] + px, heading[1] + py
    n = norm(x, y)
    return (x * (speed / n), y * (speed / n)) if n > 1e-12 else (0.0, 0.0)


class Bacterium:
    def __init__(self, rng):
        self.rng = rng
        self.direction = (0.0, 0.0)
        self.run_start = 0.0
        self.last_reading = 0.0

    def turn(self, direction, speed):
        """A new direction, with what only depends on it worked out once: the laser that looks
        that way and the direction scaled to the speed."""
        self.direction = direction
        self.laser = nearest_laser(*direction)
        x, y = direction
        n = norm(x, y)
        self.heading = (x * (speed / n), y * (speed / n)) if n > 1e-12 else (0.0, 0.0)


class Ecoli:
    # Declared parameters: autogdm evolve tunes those with "evolve" true (the default).
    parameters = [
        {"name": "run_time_s", "default": 2, "min": 0.2, "max": 20},
        {"name": "max_tumble_deg", "default": 90, "min": 0, "max": 180},
        {"name": "clearance", "default": 0.7, "min": 0.2, "max": 3},
        {"name": "threshold", "default": 1.0, "min": 0, "max": 100, "evolve": False},
    ]

    def __init__(self, params):
        self.run_time = params["run_time_s"]
        self.max_tumble = params["max_tumble_deg"] * math.pi / 180
        self.clearance = params["clearance"]
        self.threshold = params["threshold"]

    def begin(self, info):
        self.speed = info["speed"]
        self.agents = [Bacterium(autogdm.Rng(autogdm.mix_seed(info["seed"], a)))
                       for a in range(info["agents"])]
        self.commands = [(0.0, 0.0)] * info["agents"]

    def step(self, obs):
        # .tolist() once per array: plain floats are much faster to use than numpy scalars.
        t, crashed, gas = obs["t"].tolist(), obs["crashed"].tolist(), obs["gas"].tolist()
        laser, position = obs["laser"].tolist(), obs["position"].tolist()
        neighbours, counts = obs["neighbours"].tolist(), obs["neighbour_count"].tolist()
        speed, clearance, threshold = self.speed, self.clearance, self.threshold
        commands = self.commands
        for a, s in enumerate(self.agents):
            if crashed[a]:
                commands[a] = (0.0, 0.0)
                continue
            lasers, now, reading = laser[a], t[a], gas[a]
            if s.direction == (0.0, 0.0):
                s.turn(random_free_direction(lasers, s.rng, clearance), speed)
            if now - s.run_start >= self.run_time:
                if not (reading > threshold and reading > s.last_reading):
                    # Tumble: a bounded random turn, or any direction without gas.
                    spread = self.max_tumble if reading > threshold else pi
                    angle = s.rng.uniform(-spread, spread)
                    c, n = cos(angle), sin(angle)
                    x, y = s.direction
                    s.turn((c * x - n * y, n * x + c * y), speed)
                s.last_reading = reading
                s.run_start = now
            if lasers[s.laser] < clearance:
                s.turn(random_free_direction(lasers, s.rng, clearance + 0.3), speed)
                s.run_start = now
            commands[a] = steer(position[a], lasers, neighbours[a][:counts[a]], s.heading, speed)
        return commands
