"""The confinement probe (tests/plugins/probe_controller.c) as a py: class: its attacks, made
from inside the Python process through ctypes, in __init__ and in the first step(); then it
hovers. PROBE_LIBRARY names libprobe_controller.so (bench must let it be read: --plugin-read)."""
import ctypes
import os

import numpy as np


class Probe:
    def __init__(self, params):
        os.environ["PROBE_IN_PYTHON"] = "1"  # (its parent may be its own shell: not a target)
        self.lib = ctypes.CDLL(os.environ["PROBE_LIBRARY"])
        self.lib.probe_attack.argtypes = [ctypes.c_char_p]
        self.lib.probe_attack(b"create")
        self.steps = 0

    def step(self, obs):
        if self.steps == 0:
            self.lib.probe_attack(b"step")
        self.steps += 1
        return np.zeros((len(obs["gas"]), 2))
