"""autogdm from Python: gas environments as numpy, the benchmark's swarm simulator step by step,
and the scorer (docs/python.md).

    import autogdm
    env = autogdm.open("demo-output/env-0")          # grid, occupancy, gas and wind as numpy
    sim = autogdm.Simulator("demo-output", agents=3)  # the world and rules of `autogdm bench`
    obs, info = sim.reset()
    obs, reward, terminated, truncated, info = sim.step(actions)
    summary = autogdm.bench("demo-output", ["ecoli", "py:my_controller.py"])
"""

from ._core import Error, Rng, hypot, mix_seed, spawn_seed
from ._core import write_synthetic_environment as synthetic_environment
from .environment import Environment, Field, open
from .simulator import Simulator, run_controller
from .tools import bench, evolve, tool

__version__ = "0.1.0"
__all__ = [
    "Environment",
    "Error",
    "Field",
    "Rng",
    "Simulator",
    "bench",
    "evolve",
    "hypot",
    "mix_seed",
    "open",
    "run_controller",
    "spawn_seed",
    "synthetic_environment",
    "tool",
]
