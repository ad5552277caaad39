#!/usr/bin/env python3
"""autogdm from Python in one script: open an environment, plot its gas, fly a hand-written
controller through autogdm.Simulator, and score a py: controller against a built-in with
autogdm.bench. No notebook needed.

    python3 examples/python/quickstart.py --env demo-output/env-0 --out /tmp/quickstart

Without --env it writes the synthetic test room (a known plume, no CFD) into OUT and uses that.
"""
import argparse
import math
import os
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import autogdm  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent


class UpwindSurge:
    """Per agent: sweep straight legs until a reading passes `threshold` ppm, then fly upwind
    while it smells gas, casting across the wind when it loses it. Walls push it away."""

    def __init__(self, threshold=0.5):
        self.threshold = threshold

    def begin(self, info):
        self.speed = info["speed"]
        self.rng = autogdm.Rng(info["seed"])
        self.heading = [self.rng.uniform(0, 2 * math.pi) for _ in range(info["agents"])]
        self.cast = [1.0] * info["agents"]

    def step(self, obs):
        n = len(obs["gas"])
        out = np.zeros((n, 2))
        for a in range(n):
            lasers = obs["laser"][a]
            wx, wy = obs["wind"][a]
            if obs["gas"][a] > self.threshold and math.hypot(wx, wy) > 1e-3:
                self.heading[a] = math.atan2(-wy, -wx)  # upwind
            elif obs["gas"][a] > 0 and self.rng.uniform() < 0.05:
                self.cast[a] = -self.cast[a]
                self.heading[a] += self.cast[a] * math.pi / 2  # cast across
            if min(lasers) < 0.5:
                k = int(np.argmax(lasers))  # the freest direction
                self.heading[a] = k * math.pi / 2 + self.rng.uniform(-0.6, 0.6)
            out[a] = (self.speed * math.cos(self.heading[a]),
                      self.speed * math.sin(self.heading[a]))
        return out


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", help="an environment folder (default: a synthetic room in OUT)")
    p.add_argument("--out", default="quickstart-output")
    p.add_argument("--episodes", type=int, default=3)
    args = p.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env_path = args.env
    if not env_path:
        env_path = out / "synthetic-room"
        autogdm.synthetic_environment(env_path)

    # 1. The environment as numpy.
    env = autogdm.open(env_path)
    g = env.grid
    print("%s: %d x %d x %d cells of %g m, %d gas frames, source at %s" % (
        env.name, g["nx"], g["ny"], g["nz"], g["cell"], len(env.gas),
        tuple(round(v, 2) for v in env.source)))
    k = min(g["nz"] - 1, int((env.source[2] - g["origin"][2]) / g["cell"]))
    last = env.gas[-1][k]
    extent = (g["origin"][0], g["origin"][0] + g["nx"] * g["cell"],
              g["origin"][1], g["origin"][1] + g["ny"] * g["cell"])
    fig, ax = plt.subplots(figsize=(6, 5))
    im = ax.imshow(np.log10(np.maximum(last, 1e-3)), origin="lower", extent=extent, cmap="magma")
    ax.contour(env.occupancy[k] == 1, levels=[0.5], colors="white", extent=extent,
               linewidths=0.8)
    ax.plot(env.source[0], env.source[1], "c*", markersize=12)
    fig.colorbar(im, label="log10 concentration [ppm]")
    ax.set(title="gas at z = %.2f m, t = %g s" % (env.source[2], env.gas.times[-1]),
           xlabel="x [m]", ylabel="y [m]")
    fig.savefig(out / "gas.png", dpi=100)
    print("wrote", out / "gas.png")

    # 2. A hand-written controller through the simulator, episode by episode.
    sim = autogdm.Simulator(env_path, agents=3)
    for episode in range(args.episodes):
        result = autogdm.run_controller(sim, UpwindSurge())
        print("episode %d: success %s, first arrival %.1f s, average distance %.2f m" % (
            episode, result["success"], result["time_to_source"], result["avg_distance"]))

    # 3. The same scoring as `autogdm bench`: a py: controller against the built-in it copies.
    summary = autogdm.bench(env_path, ["ecoli", "py:%s" % (HERE / "ecoli_controller.py")],
                            out=out / "bench", repeats=5, bootstrap=1000)
    for c in summary["controllers"]:
        print("%-22s success %5.1f %%" % (c["label"], c["metrics"]["success_rate"]["mean"]))
    print("report in", summary["report"])


if __name__ == "__main__":
    main()
