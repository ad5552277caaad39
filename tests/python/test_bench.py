"""py: controllers inside autogdm bench and evolve."""
import csv
import json
import subprocess

import pytest

import autogdm


def runs(report):
    with open(report / "runs.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "controller"} for r in csv.DictReader(f)]


@pytest.mark.parametrize("rules", ["swarmulator", "autogdm-1"])
def test_python_ecoli_gives_the_builtins_runs(dataset, ecoli_py, tmp_path, rules):
    builtin = autogdm.bench(dataset, ["ecoli"], out=tmp_path / "b", repeats=5, bootstrap=10,
                            rules=rules)
    python = autogdm.bench(dataset, ["py:%s" % ecoli_py], out=tmp_path / "p", repeats=5,
                           bootstrap=10, rules=rules)
    assert runs(tmp_path / "b") == runs(tmp_path / "p")
    described = python["controllers"][0]
    assert described["kind"] == "python" and described["class"] == "Ecoli"
    assert described["parameters"]["run_time_s"] == 2
    assert builtin["controllers"][0]["kind"] == "builtin"


def test_parameters_file_and_class_name(dataset, ecoli_py, tmp_path):
    params = tmp_path / "p.json"
    params.write_text(json.dumps({"run_time_s": 4}))
    s = autogdm.bench(dataset, ["py:%s:Ecoli:%s" % (ecoli_py, params)], repeats=1, bootstrap=10)
    assert s["controllers"][0]["parameters"]["run_time_s"] == 4


FAILING = '''
import numpy as np

class Flaky:
    def begin(self, info):
        self.n = info["agents"]
        self.calls = 0

    def step(self, obs):
        self.calls += 1
        if MODE == "raise" and self.calls == 20:
            return helper()
        if MODE == "shape":
            return np.zeros((self.n, 3))
        if MODE == "nan":
            return [[float("nan"), 0.0]] * self.n
        return np.zeros((self.n, 2))

def helper():
    raise KeyError("lost my way")
'''


@pytest.mark.parametrize("mode,message", [
    ("raise", r"Flaky.step raised KeyError: 'lost my way' at .*flaky_raise.py\", line \d+, in helper"),
    ("shape", r"returned an array of shape \(3, 3\) for 3 agents"),
    ("nan", r"not a finite number"),
])
def test_a_failing_controller_fails_its_runs_only(dataset, tmp_path, mode, message):
    f = tmp_path / ("flaky_%s.py" % mode)
    f.write_text('MODE = "%s"\n' % mode + FAILING)
    out = tmp_path / "report"
    proc = subprocess.run([autogdm.tool("bench"), "--dataset", str(dataset), "--controller",
                           "py:%s" % f, "--controller", "random-walker", "--repeats", "2",
                           "--bootstrap", "10", "--quiet", "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr
    rows = list(csv.DictReader(open(out / "runs.csv", newline="")))
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 4 and all(r["controller"] == "py:flaky_%s" % mode for r in failed)
    assert all(r["status"] == "ok" for r in rows if r["controller"] == "random-walker")
    import re
    assert re.search(message, failed[0]["failure"]), failed[0]["failure"]
    if mode == "raise":
        logs = list((out / "logs").rglob("*.log"))
        assert logs and "Traceback" in logs[0].read_text()


@pytest.mark.parametrize("text,message", [
    ("class A:\n    pass\n", "defines no class with a step method"),
    ("class A:\n    def step(self, o): pass\nclass B(A):\n    pass\n", "several classes"),
    ("import nonexistent_module_xyz\n", "ModuleNotFoundError"),
    ("class A:\n    parameters = [{'name': 'k'}]\n    def step(self, o): pass\n",
     "needs a name and a numeric default"),
])
def test_unusable_files_are_refused_before_any_run(dataset, tmp_path, text, message):
    f = tmp_path / "bad.py"
    f.write_text(text)
    with pytest.raises(autogdm.Error, match=message):
        autogdm.bench(dataset, ["py:%s" % f], repeats=1)
    with pytest.raises(autogdm.Error, match="no such file"):
        autogdm.bench(dataset, ["py:%s" % (tmp_path / "absent.py")], repeats=1)


def test_evolve_tunes_a_python_controller(dataset, ecoli_py, tmp_path):
    out = tmp_path / "best.json"
    best = autogdm.evolve(dataset, "py:%s" % ecoli_py, out, population=4, generations=2,
                          environments=2)
    genes = best["parameters"]
    assert set(genes) >= {"run_time_s", "max_tumble_deg", "clearance"}
    assert 0.2 <= genes["run_time_s"] <= 20
