"""Statistics of environment folders at one layer, for putting a generated set beside an imported
one (scripts/autogdm_2021/compare.sh): the time-averaged concentration (peak, 95th percentile,
plume extent: the free area whose mean is over 1 ppm) and the wind speed over free cells (median,
90th percentile, largest), each per environment and as the set's median and range.

  /usr/bin/python3 env_stats.py LAYER DIR...    LAYER: source (the source's height) or floor
                                                (the lowest layer); an imported environment has
                                                one layer, used for either
"""
import json
import os
import sys

import h5py
import hdf5plugin  # noqa: F401  (the zstd filter)
import numpy as np


def layer_index(z, cell, where, source_z):
    if where == "floor" or len(z) == 1:
        return 0
    # As bench's world picks its layer (floor((h - origin) / cell)), with the cell recovered
    # from the axis rounded so that a source on a cell boundary lands where bench puts it.
    return int(np.clip(np.floor((source_z - (z[0] - cell / 2)) / cell + 1e-9), 0, len(z) - 1))


def stats(folder, where):
    out = {"environment": os.path.basename(os.path.normpath(folder))}
    with h5py.File(os.path.join(folder, "gas.h5"), "r") as g:
        z = g["z"][:]
        cell = float(g["x"][1] - g["x"][0])
        source_z = float(g["source_positions"][0][2])
        k = layer_index(z, cell, where, source_z)
        free = g["occupancy"][k] == 0
        mean = g["concentration"][:, k, :, :].mean(axis=0)
        values = mean[free]
        out["layer_z_m"] = round(float(z[k]), 3)
        out["peak_ppm"] = float(values.max())
        out["p95_ppm"] = float(np.percentile(values, 95))
        out["plume_m2"] = float((values > 1.0).sum() * cell * cell)
    wind_path = os.path.join(folder, "wind.h5")
    if os.path.exists(wind_path):
        with h5py.File(wind_path, "r") as w:
            kw = min(k, w["wind"].shape[1] - 1)
            speed = np.linalg.norm(w["wind"][:, kw, :, :, :2], axis=-1).mean(axis=0)
            free_w = w["occupancy"][kw] == 0
            s = speed[free_w]
            out["wind_median_ms"] = float(np.median(s))
            out["wind_p90_ms"] = float(np.percentile(s, 90))
            out["wind_max_ms"] = float(s.max())
            out["still_fraction"] = float((s < 0.01).mean())
    return out


def main():
    where, folders = sys.argv[1], sys.argv[2:]
    rows = [stats(f, where) for f in folders]
    keys = ["peak_ppm", "p95_ppm", "plume_m2", "wind_median_ms", "wind_p90_ms", "wind_max_ms",
            "still_fraction"]
    summary = {}
    for key in keys:
        v = [r[key] for r in rows if key in r]
        if v:
            summary[key] = {"median": float(np.median(v)), "min": float(min(v)),
                            "max": float(max(v))}
    json.dump({"layer": where, "environments": rows, "summary": summary}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
