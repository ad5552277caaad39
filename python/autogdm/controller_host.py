"""Runs a py: controller class outside bench, confined like an exec: program (--py-isolation host).

    python3 -m autogdm.controller_host FILE.py [CLASS]             the exec: protocol on stdin/stdout
    python3 -m autogdm.controller_host --describe FILE.py [CLASS]  prints {"class", "parameters"}

autogdm bench starts it through autogdm-plugin-host, so the class runs in the plug-in's namespaces,
under its file rules and system-call policy, and only its commands come back. The class sees what
it sees inside bench (docs/python.md): cls(params) with the declared defaults overlaid with
PARAMS.json (sent in the begin message), begin(info), step(obs) with the same numpy arrays,
rewritten in place, and end(). Numbers travel as JSON written to round trip, so a run gives the
same commands, and the same runs.csv, as the class inside bench.
"""
import importlib.util
import json
import math
import sys
import traceback

import numpy as np


def load_class(path, class_name):
    spec = importlib.util.spec_from_file_location("autogdm_hosted_controller", path)
    if spec is None:
        raise SystemExit("%s: Python cannot load this file" % path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["autogdm_hosted_controller"] = module
    spec.loader.exec_module(module)
    if not class_name:
        found = [name for name, v in vars(module).items()
                 if isinstance(v, type) and hasattr(v, "step")
                 and v.__module__ == "autogdm_hosted_controller"]
        if len(found) != 1:
            raise SystemExit("%s: %s" % (path, "defines no class with a step method" if not found
                                         else "defines several classes with a step method (%s): "
                                         "name one, py:FILE.py:CLASS" % ", ".join(found)))
        class_name = found[0]
    if not hasattr(module, class_name):
        raise SystemExit("%s: has no class %s" % (path, class_name))
    cls = getattr(module, class_name)
    if not hasattr(cls, "step"):
        raise SystemExit("%s: %s has no step(observation) method" % (path, class_name))
    return class_name, cls


class Arrays:
    """The observation as the bridge inside bench gives it (python/src/observations.hpp)."""

    def __init__(self, agents, has_wind):
        n, m = agents, max(0, agents - 1)
        self.n, self.m = n, m
        self.d = {"t": np.zeros(n), "crashed": np.zeros(n, dtype=bool),
                  "position": np.zeros((n, 2)), "velocity": np.zeros((n, 2)),
                  "laser": np.zeros((n, 4)), "gas": np.zeros(n), "has_wind": bool(has_wind),
                  "wind": np.zeros((n, 2)), "neighbours": np.zeros((n, m, 4)),
                  "neighbour_count": np.zeros(n, dtype=np.int32)}

    def fill(self, message):
        d = self.d
        for a, o in enumerate(message["agents"]):
            d["t"][a] = message["t"]
            d["crashed"][a] = o["crashed"]
            d["position"][a] = (o["x"], o["y"])
            d["velocity"][a] = (o["vx"], o["vy"])
            d["laser"][a] = o["laser"]
            d["gas"][a] = o["gas"]
            d["wind"][a] = o["wind"] if o["wind"] is not None else (0.0, 0.0)
            near = o["neighbours"][:self.m]
            d["neighbour_count"][a] = len(near)
            for s in range(self.m):
                if s < len(near):
                    x = near[s]
                    d["neighbours"][a, s] = (x["id"], x["x"], x["y"], x["gas"])
                else:
                    d["neighbours"][a, s] = math.nan
        return d


def commands_of(answer, n):
    a = np.asarray(answer, dtype=float)
    if a.ndim != 2 or a.shape != (n, 2):
        raise ValueError("step() returned shape %s for %d agents: expected (%d, 2)"
                         % (a.shape, n, n))
    return a.tolist()


def main(argv):
    describe = len(argv) > 0 and argv[0] == "--describe"
    if describe:
        argv = argv[1:]
    if not argv:
        raise SystemExit(__doc__)
    path, class_name = argv[0], argv[1] if len(argv) > 1 else ""
    class_name, cls = load_class(path, class_name)
    declared = getattr(cls, "parameters", [])
    if describe:
        print(json.dumps({"class": class_name, "parameters": declared}))
        return 0
    out = sys.stdout
    instance, arrays, agents = None, None, 0
    for line in sys.stdin:
        message = json.loads(line)
        kind = message.get("type")
        if kind == "begin":
            params = {p["name"]: p["default"] for p in declared}
            params.update(message.get("params") or {})
            instance = cls() if cls.__init__ is object.__init__ else cls(params)
            agents = message["agents"]
            arrays = Arrays(agents, message["has_wind"])
            info = {k: message[k] for k in ("agents", "dt", "speed", "run_length", "laser_range",
                                            "seed", "has_wind") if k in message}
            info["protocol"] = 1
            info["arena_half_size"] = tuple(message.get("arena_half_size", (0.0, 0.0)))
            info["starts"] = [tuple(s) for s in message.get("starts", [])]
            if hasattr(instance, "begin"):
                instance.begin(info)
            out.write('{"type":"ready"}\n')
            out.flush()
        elif kind == "step":
            commands = commands_of(instance.step(arrays.fill(message)), agents)
            out.write(json.dumps({"commands": commands}) + "\n")
            out.flush()
        else:
            if instance is not None and hasattr(instance, "end"):
                instance.end()
            break
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc()
        sys.exit(1)
