"""Environment folders (docs/format.md) as Python objects with lazy numpy readers."""

import builtins
import json
import math
import os

import numpy as np

from . import _core


class Field:
    """One gas.h5 or wind.h5: frames are read (decompressed, checksum-verified) only when asked
    for and kept in a bounded cache; nothing reads the whole file at once.

    frame(k) / field[k]: array (nz, ny, nx) float32 for gas (ppm), (nz, ny, nx, 3) for wind (m/s),
    read-only, z-major as stored. sample(points, t): values at points (m, 3) metres, trilinear in
    space, held (or linear) in time, exactly as autogdm's own sampler gives them.
    """

    def __init__(self, path, cache_bytes=256 << 20):
        self._reader = _core.FieldReader(os.fspath(path), cache_bytes)
        self.path = self._reader.path
        self.kind = self._reader.kind
        self.grid = self._reader.grid
        self.times = self._reader.times

    def __len__(self):
        return len(self._reader)

    def __getitem__(self, k):
        if isinstance(k, slice):
            return [self._reader.frame(i) for i in range(*k.indices(len(self)))]
        return self._reader.frame(k)

    def __iter__(self):
        for k in range(len(self)):
            yield self._reader.frame(k)

    def frame(self, k):
        return self._reader.frame(k)

    def frame_at(self, t):
        """The frame held at time t (the last one at or before t, clamped to the first)."""
        if not math.isfinite(t):
            raise ValueError("frame_at(%r): t must be a finite time in seconds" % (t,))
        k = max(0, int(np.searchsorted(self.times, t, side="right")) - 1)
        return self._reader.frame(k)

    def sample(self, points, t, time="hold"):
        return self._reader.sample(points, t, time)

    def at(self, x, y, z, t, time="hold"):
        return self._reader.sample([[x, y, z]], t, time)[0]

    @property
    def occupancy(self):
        """(nz, ny, nx) uint8: 0 free, 1 solid, 2 outlet."""
        return self._reader.occupancy

    @property
    def sources(self):
        return self._reader.sources

    @property
    def provenance(self):
        return self._reader.provenance

    @property
    def release(self):
        return self._reader.release

    @property
    def gas(self):
        return self._reader.gas

    def __repr__(self):
        g = self.grid
        return "<autogdm.Field %s %s: %d frames, %d x %d x %d cells of %g m>" % (
            self.kind, self.path, len(self), g["nx"], g["ny"], g["nz"], g["cell"])


class Environment:
    """An environment folder: its record (env.json), grid, occupancy, source, gas and wind."""

    def __init__(self, path):
        path = os.fspath(path)
        if os.path.isfile(path) and path.endswith(".h5"):
            gas_path, folder = path, os.path.dirname(path) or "."
        else:
            folder, gas_path = path, os.path.join(path, "gas.h5")
        if not os.path.isdir(folder):
            raise FileNotFoundError("%s: no such environment folder" % folder)
        if not os.path.exists(gas_path):
            raise FileNotFoundError(
                "%s: no gas.h5 (run `autogdm run %s` first)" % (folder, folder))
        self.path = folder
        self.name = os.path.basename(os.path.abspath(folder))
        self.gas = Field(gas_path)
        if self.gas.kind != "gas":
            raise ValueError("%s: is a %s file, not a gas file (open the environment folder, or "
                             "its gas.h5)" % (gas_path, self.gas.kind))
        wind_path = os.path.join(folder, "wind.h5")
        self.wind = Field(wind_path) if os.path.exists(wind_path) else None
        self.record = self._json("env.json")
        self.status = self._json("status.json")
        self._plans = {}

    def _json(self, name):
        p = os.path.join(self.path, name)
        if not os.path.exists(p):
            return {}
        with builtins.open(p, encoding="utf-8") as f:
            try:
                return json.load(f)
            except ValueError as e:
                raise _core.Error("%s: not valid JSON (%s)" % (p, e)) from None

    @property
    def grid(self):
        return self.gas.grid

    @property
    def occupancy(self):
        return self.gas.occupancy

    @property
    def sources(self):
        return self.gas.sources

    @property
    def source(self):
        """The (first) gas source's centre (x, y, z), metres."""
        return self.gas.sources[0]["position"]

    @property
    def provenance(self):
        """Every stage's resolved options and outputs: env.json's stages, else gas.h5's record."""
        return self.record.get("stages") or self.gas.provenance

    def plan(self, flight_height=None, walls="auto"):
        """The horizontal slice the simulator flies in: solid and region (ny, nx) uint8,
        path_to_source (ny, nx) metres, walls (m, 4) segments x0, y0, x1, y1, the source."""
        key = (flight_height, walls)
        if key not in self._plans:
            self._plans[key] = _core.load_world(
                os.path.join(self.path, "gas.h5"),
                -1.0 if flight_height is None else float(flight_height), True, walls)
        return self._plans[key]

    @property
    def walls(self):
        return self.plan()["walls"]

    def __repr__(self):
        return "<autogdm.Environment %s: %s, wind %s>" % (
            self.path, self.gas, "yes" if self.wind else "no")


def open(path):
    """Opens an environment folder (or its gas.h5)."""
    return Environment(path)
