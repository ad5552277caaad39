"""The swarm simulator of `autogdm bench`, step by step, with a Gymnasium-style API."""

import difflib
import os

import numpy as np

from . import _core

_SENSOR_KEYS = {"gas": "gas_sensor", "model": "gas_sensor", "rate": "sensor_rate",
                "rate_hz": "sensor_rate"}


def _option_name(key, names):
    name = key.replace("-", "_")
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        raise ValueError("unknown simulator option %r%s (the options of `autogdm bench --help`)" % (
            key, "; did you mean %r?" % close[0] if close else ""))
    return name


class Simulator:
    """One environment or a dataset, flown by `agents` agents under `autogdm bench`'s world rules
    (rules="swarmulator", its default, or "autogdm-1"), with its sensors and metrics.

    Simulator(path, agents=3, rules="swarmulator", sensors=None, seed=1, repeats=10, **options)

    sensors: None (ideal), a gas sensor model name ("ideal", "mox", "pid") or a dict of sensor
    options ({"gas": "mox", "rate": 4, "mox_noise": 0.02, "anemometer_noise": 0.05}). options:
    any other `autogdm bench` option by its name (success_radius=1.0, run_length=300, ...).
    seed is bench's --seed: reset(environment=e, repeat=r) starts from the same spawns and gives
    the controller the same seed as `autogdm bench --seed SEED` does for that run.

    reset() -> (observation, info); step(actions) -> (observation, reward, terminated, truncated,
    info). actions: (agents, 2) body-frame velocities, m/s. The observation is a dict of numpy
    arrays (docs/python.md): what a real robot senses, never the source. reward: the number of
    agents that reached the source for the first time in this step. truncated: the run length is
    over; terminated: every agent has crashed (the rest of the run is then played to its end so
    that info["result"] is bench's). info: privileged state for analysis (world positions,
    distance to the source), and at the end "result", the run as runs.json records it.
    """

    def __init__(self, path, agents=3, rules="swarmulator", sensors=None, seed=1, repeats=10,
                 **options):
        names = _core.sim_option_names()
        given = {"agents": int(agents), "rules": rules}
        if isinstance(sensors, str):
            given["gas_sensor"] = sensors
        elif isinstance(sensors, dict):
            for key, value in sensors.items():
                given[_option_name(_SENSOR_KEYS.get(key, key), names)] = value
        elif sensors is not None:
            raise TypeError("sensors must be None, a model name or a dict of sensor options")
        for key, value in options.items():
            given[_option_name(key, names)] = value
        try:
            self._core = _core.SimulatorCore(os.fspath(path), given, int(seed))
        except KeyError as e:  # pragma: no cover - names are checked above
            raise ValueError("unknown simulator option %s" % e) from None
        self.seed = int(seed)
        self.repeats = int(repeats)
        self.environments = self._core.environments
        self.agents = self._core.agents
        self.dt = self._core.dt
        self.speed = self._core.speed
        self.run_length = self._core.run_length
        self._episode = -1
        self.observation_space, self.action_space = _spaces(self.agents, self.speed)

    @property
    def options(self):
        """Every simulation option, resolved (as summary.json's "options" records them)."""
        return self._core.options

    def reset(self, seed=None, options=None, environment=None, repeat=None):
        """Starts an episode. Without environment / repeat: the next (environment, repeat) in
        bench's order (every repeat of the first environment, then the next). environment: an
        index or a folder name. seed: a new bench --seed from now on."""
        options = dict(options or {})
        environment = options.pop("environment", environment)
        repeat = options.pop("repeat", repeat)
        if options:
            raise ValueError("reset(options=...) knows environment and repeat, not %s" %
                             ", ".join(sorted(options)))
        if seed is not None:
            self.seed = int(seed)
        if environment is None and repeat is None:
            self._episode += 1
            environment = self._episode // self.repeats % len(self.environments)
            repeat = self._episode % self.repeats
        if isinstance(environment, str):
            names = [os.path.basename(e) for e in self.environments]
            if environment not in names:
                raise ValueError("no environment %r in %s" % (environment, ", ".join(names)))
            environment = names.index(environment)
        environment, repeat = int(environment or 0), int(repeat or 0)
        if not 0 <= environment < len(self.environments):
            raise ValueError("reset(environment=%d): there are %d environments (0 .. %d)" %
                             (environment, len(self.environments), len(self.environments) - 1))
        if repeat < 0:
            raise ValueError("reset(repeat=%d): a repeat is a number from 0 (bench's repeat "
                             "index, which draws the spawns)" % repeat)
        return self._core.reset(environment, repeat, self.seed)

    def step(self, actions):
        return self._core.step(actions)

    def result(self):
        """The finished episode's result (runs.json's fields), or None while it runs."""
        return self._core.result()

    @property
    def world(self):
        """The current environment as the simulator sees it (solid, region, walls, source)."""
        return self._core.world()


def run_controller(simulator, controller, environment=None, repeat=None):
    """Flies one episode with a controller object of the py: interface (begin(info) optional,
    step(observation) -> (agents, 2) actions, end() optional) and returns its result."""
    obs, info = simulator.reset(environment=environment, repeat=repeat)
    if hasattr(controller, "begin"):
        controller.begin(info)
    while True:
        obs, _, terminated, truncated, step_info = simulator.step(controller.step(obs))
        if terminated or truncated:
            break
    if hasattr(controller, "end"):
        controller.end()
    return step_info["result"]


def _spaces(n, speed):
    m = max(0, n - 1)
    shapes = {"t": (n,), "crashed": (n,), "position": (n, 2), "velocity": (n, 2),
              "laser": (n, 4), "gas": (n,), "has_wind": (), "wind": (n, 2),
              "neighbours": (n, m, 4), "neighbour_count": (n,)}
    try:
        import gymnasium
        from gymnasium import spaces
    except ImportError:
        return ({k: {"shape": s} for k, s in shapes.items()},
                {"shape": (n, 2), "low": -speed, "high": speed, "dtype": "float64"})
    del gymnasium
    inf = np.inf
    box = lambda shape, lo=-inf, hi=inf: spaces.Box(lo, hi, shape, np.float64)  # noqa: E731
    obs = spaces.Dict({
        "t": box((n,), 0), "crashed": spaces.MultiBinary(n), "position": box((n, 2)),
        "velocity": box((n, 2)), "laser": box((n, 4), 0), "gas": box((n,)),
        "has_wind": spaces.Discrete(2), "wind": box((n, 2)), "neighbours": box((n, m, 4)),
        "neighbour_count": spaces.Box(0, m, (n,), np.int32)})
    return obs, spaces.Box(-speed, speed, (n, 2), np.float64)
