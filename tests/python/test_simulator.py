"""autogdm.Simulator: the same runs as autogdm bench, a Gymnasium-style loop, bad actions as
Python exceptions."""
import importlib.util
import json
import math

import numpy as np
import pytest

import autogdm


def load_ecoli(path):
    spec = importlib.util.spec_from_file_location("ecoli_controller", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.Ecoli


def defaults(cls):
    return {p["name"]: p["default"] for p in cls.parameters}


def comparable(run):
    """A run without what depends on the machine or on bench's plotting (tracks)."""
    run = {k: v for k, v in run.items() if k not in ("wall_seconds", "track_dt")}
    run["agents"] = [{k: v for k, v in a.items() if k != "track"} for a in run["agents"]]
    return run


@pytest.mark.parametrize("rules", ["swarmulator", "autogdm-1"])
def test_simulator_reproduces_autogdm_bench(dataset, ecoli_py, tmp_path, rules):
    repeats = 3
    summary = autogdm.bench(dataset, ["ecoli"], out=tmp_path / "report", repeats=repeats,
                            bootstrap=10, rules=rules, seed=7)
    assert summary["report"]
    with open(tmp_path / "report" / "runs.json") as f:
        runs = json.load(f)["controllers"][0]["runs"]
    Ecoli = load_ecoli(ecoli_py)
    sim = autogdm.Simulator(dataset, rules=rules, seed=7, repeats=repeats)
    for run in runs:
        result = autogdm.run_controller(sim, Ecoli(defaults(Ecoli)), environment=run["environment"],
                                        repeat=run["repeat"])
        assert comparable(result) == comparable(run)  # every number, to the last bit
    assert len(runs) == 2 * repeats and any(r["success"] for r in runs)


def test_reset_and_step_follow_gymnasium(env):
    sim = autogdm.Simulator(env, agents=2, run_length=5, success_radius=1.0)
    obs, info = sim.reset()
    assert info["agents"] == 2 and info["steps"] == 50 and info["environment"] == "room-a"
    assert obs["position"].shape == (2, 2) and obs["laser"].shape == (2, 4)
    assert obs["neighbours"].shape == (2, 1, 4) and obs["has_wind"]
    np.testing.assert_array_equal(obs["position"], 0)  # odometry starts at the spawn
    total, steps = 0.0, 0
    while True:
        obs2, reward, terminated, truncated, info = sim.step(np.full((2, 2), 0.3))
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert steps == 50 and truncated and not terminated
    assert info["result"]["run_length"] == 5
    assert total == sum(a["reached"] for a in info["result"]["agents"])
    assert sim.result() == info["result"]
    # Observations are copies: keeping one does not see later steps.
    assert not np.array_equal(obs["position"], obs2["position"])
    with pytest.raises(RuntimeError, match="episode is over"):
        sim.step(np.zeros((2, 2)))
    # The same (environment, repeat) twice: the same episode.
    a, _ = sim.reset(environment=0, repeat=4)
    b, _ = sim.reset(options={"environment": "room-a", "repeat": 4})
    np.testing.assert_array_equal(a["laser"], b["laser"])


def test_bad_actions_and_options_raise(env):
    sim = autogdm.Simulator(env)
    sim.reset()
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        sim.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="shape"):
        sim.step([1.0, 2.0])
    with pytest.raises(ValueError, match="not numbers"):
        sim.step("fast")
    bad = np.zeros((3, 2))
    bad[1, 0] = math.nan
    with pytest.raises(ValueError, match=r"actions\[1\] is not finite"):
        sim.step(bad)
    sim.step(np.zeros((3, 2)))  # the episode is still usable
    with pytest.raises(ValueError, match=r"reset\(repeat=-1\)"):
        sim.reset(repeat=-1)
    with pytest.raises(ValueError, match=r"reset\(environment=5\): there are 1 environments"):
        sim.reset(environment=5)
    with pytest.raises(ValueError, match="did you mean 'success_radius'"):
        autogdm.Simulator(env, sucess_radius=1)
    with pytest.raises(autogdm.Error, match="--gas-sensor"):
        autogdm.Simulator(env, sensors="nose")
    with pytest.raises(autogdm.Error, match="no such dataset or environment folder"):
        autogdm.Simulator(env / "nowhere")


def test_a_raising_controller_raises_in_python(env):
    class Broken:
        def step(self, obs):
            raise ZeroDivisionError("on purpose")

    with pytest.raises(ZeroDivisionError, match="on purpose"):
        autogdm.run_controller(autogdm.Simulator(env), Broken())


def test_sensors_reach_the_observation(env):
    ideal = autogdm.Simulator(env, agents=1, rules="autogdm-1")
    mox = autogdm.Simulator(env, agents=1, rules="autogdm-1", sensors={"gas": "mox", "rate": 4})
    assert mox.options["gas_sensor"] == "mox" and mox.options["sensor_rate"] == 4
    readings = {}
    for name, sim in (("ideal", ideal), ("mox", mox)):
        sim.reset(environment=0, repeat=0)
        values = []
        for _ in range(30):
            obs, *_ = sim.step(np.zeros((1, 2)))
            values.append(float(obs["gas"][0]))
        readings[name] = values
    assert readings["ideal"] != readings["mox"]
