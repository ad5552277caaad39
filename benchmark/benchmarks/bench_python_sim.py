#!/usr/bin/env python3
"""bench-python-sim: autogdm.Simulator.step in a Python loop, agent-steps per wall second, with
actions from a numpy array (the loop and the simulator only) and with the ecoli built-in written
in Python (examples/python/ecoli_controller.py) choosing them. Medians of interleaved rounds.

    PYTHONPATH=build/python python3 benchmark/benchmarks/bench_python_sim.py [--dataset DIR]
"""
import argparse
import importlib.util
import pathlib
import statistics
import tempfile
import time

import numpy as np

import autogdm

HERE = pathlib.Path(__file__).resolve().parents[2]


def episode_rate(sim, choose, episodes):
    steps = 0
    t0 = time.perf_counter()
    for _ in range(episodes):
        obs, info = sim.reset()
        controller = choose(info)
        while True:
            obs, _, terminated, truncated, _ = sim.step(controller(obs))
            steps += 1
            if terminated or truncated:
                break
    return steps * sim.agents / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dataset", help="environment or dataset (default: the synthetic room)")
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args()
    dataset = args.dataset
    if not dataset:
        dataset = pathlib.Path(tempfile.mkdtemp()) / "room"
        autogdm.synthetic_environment(dataset)
        print("environment: synthetic 10 x 10 m room with a wall and a door (no --dataset)")
    spec = importlib.util.spec_from_file_location(
        "ecoli_controller", HERE / "examples" / "python" / "ecoli_controller.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    defaults = {q["name"]: q["default"] for q in module.Ecoli.parameters}

    def fixed(info):
        actions = np.zeros((info["agents"], 2))  # hovering: no crash ends an episode early
        return lambda obs: actions

    def ecoli(info):
        c = module.Ecoli(defaults)
        c.begin(info)
        return c.step

    sim = autogdm.Simulator(dataset, agents=3)
    rates = {"fixed": [], "ecoli": []}
    episode_rate(sim, fixed, 1)  # warm-up
    for _ in range(args.rounds):
        rates["fixed"].append(episode_rate(sim, fixed, args.episodes))
        rates["ecoli"].append(episode_rate(sim, ecoli, args.episodes))
    for name, what in (("fixed", "zero actions from one numpy array"),
                       ("ecoli", "the ecoli built-in in Python choosing them")):
        r = rates[name]
        print("Simulator.step, 3 agents, %s: %.0f agent-steps per s (median of %d rounds of %d "
              "episodes of 100 s; %.0f .. %.0f; goal >= 20000)" % (
                  what, statistics.median(r), args.rounds, args.episodes, min(r), max(r)))


if __name__ == "__main__":
    main()
