#!/usr/bin/python3
"""Interop check of the autogdm field format with h5py + hdf5plugin.

  h5py_roundtrip.py check FILE   verify a file written by autogdm (C++) holds the test pattern
  h5py_roundtrip.py write FILE   write the test pattern with h5py in the same layout

The pattern is exact in float32, so both sides compare bit for bit."""
import json
import sys

import h5py
import hdf5plugin
import numpy as np

NX, NY, NZ, NT = 12, 9, 4, 5


def pattern():
    t, z, y, x = np.meshgrid(np.arange(NT), np.arange(NZ), np.arange(NY), np.arange(NX), indexing="ij")
    values = ((x * 7 + y * 13 + z * 29 + t * 31) % 1000).astype(np.float32) * np.float32(0.25)
    values[(x + y) % 3 == 0] = 0  # sparse, like a plume
    return values


def occupancy():
    occ = np.zeros((NZ, NY, NX), np.uint8)
    occ[:, 0, :] = 1
    occ[:, :, NX - 1] = 2
    return occ


def check(path):
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "autogdm.gas", f.attrs["format"]
        assert list(f.attrs["format_version"]) == [1, 0]
        assert list(f.attrs["grid_shape_zyx"]) == [NZ, NY, NX]
        assert f.attrs["grid_cell_size"][0] == 0.1
        conc = f["concentration"]
        assert conc.shape == (NT, NZ, NY, NX), conc.shape
        assert conc.chunks[0] == 1
        assert conc.fletcher32 and conc.shuffle
        assert "32015" in {str(k) for k in conc._filters}, conc._filters
        assert np.array_equal(conc[...], pattern()), "values differ"
        assert np.array_equal(f["occupancy"][...], occupancy())
        assert np.array_equal(f["time"][...], np.arange(NT) * 1.0)
        assert f.attrs["gas"] == "ethanol"
        sources = json.loads(f.attrs["sources"])
        assert sources[0]["position"] == [0.5, 0.25, 0.15], sources
        assert np.array_equal(f["source_positions"][...], [[0.5, 0.25, 0.15]])
        assert json.loads(f.attrs["provenance"])["tool"] == "test"
    print("h5py read the C++ file: values identical")


def write(path):
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "autogdm.gas"
        f.attrs["format_version"] = np.array([1, 0], np.int32)
        f.attrs["grid_cell_size"] = np.array([0.1])
        f.attrs["grid_origin_xyz"] = np.array([0.0, 0.0, 0.0])
        f.attrs["grid_shape_zyx"] = np.array([NZ, NY, NX], np.int64)
        f.attrs["provenance"] = json.dumps({"tool": "h5py"})
        f.attrs["gas"] = "ethanol"
        f.attrs["sources"] = json.dumps([{"shape": "point", "position": [0.5, 0.25, 0.15], "size": [0, 0, 0]}])
        f.attrs["release"] = json.dumps({"filaments_per_s": 100})
        f.attrs["frames"] = np.array([NT], np.int64)
        f.create_dataset("occupancy", data=occupancy(), chunks=(NZ, NY, NX), shuffle=True, fletcher32=True,
                         **hdf5plugin.Zstd(clevel=3))
        f.create_dataset("concentration", data=pattern(), chunks=(1, NZ, NY, NX), maxshape=(None, NZ, NY, NX),
                         shuffle=True, fletcher32=True, **hdf5plugin.Zstd(clevel=3))
        f.create_dataset("time", data=np.arange(NT) * 1.0, maxshape=(None,), chunks=(16,))
    print("h5py wrote", path)


if __name__ == "__main__":
    {"check": check, "write": write}[sys.argv[1]](sys.argv[2])
