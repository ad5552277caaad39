"""autogdm.open: the readers against h5py (an independent HDF5 reader) bit for bit, and bad
files as clear Python exceptions."""
import shutil

import h5py
import hdf5plugin  # noqa: F401  (the zstd filter for h5py)
import numpy as np
import pytest

import autogdm


def test_frames_match_h5py_bit_for_bit(env):
    e = autogdm.open(env)
    with h5py.File(env / "gas.h5", "r") as f:
        stored = f["concentration"]
        assert len(e.gas) == stored.shape[0]
        for k in range(len(e.gas)):
            ours = e.gas[k]
            assert ours.dtype == np.float32 and ours.shape == stored.shape[1:]
            assert np.array_equal(ours.view(np.uint32), stored[k].view(np.uint32))
        np.testing.assert_array_equal(e.gas.times, f["time"][:])
    with h5py.File(env / "wind.h5", "r") as f:
        np.testing.assert_array_equal(e.wind[-1].view(np.uint32), f["wind"][-1].view(np.uint32))


def test_grid_occupancy_source_and_record(env):
    e = autogdm.open(env)
    g = e.grid
    assert (g["nz"], g["ny"], g["nx"]) == e.occupancy.shape == e.gas[0].shape
    assert g["cell"] == pytest.approx(0.1)
    assert e.source == pytest.approx((1.5, 5.0, 0.5))
    assert (e.occupancy == 1).any()  # the wall
    assert e.wind is not None and e.wind[0].shape == e.gas[0].shape + (3,)
    assert isinstance(e.provenance, dict)
    plan = e.plan()
    assert plan["solid"].shape == (g["ny"], g["nx"]) and plan["walls"].shape[1] == 4
    assert plan["source"] == pytest.approx(e.source)
    frames = e.gas[1:3]
    assert len(frames) == 2
    with pytest.raises(IndexError):
        e.gas[len(e.gas)]
    with pytest.raises(ValueError):
        e.gas[0][0, 0, 0] = 1  # frames are read-only views of the cache


def test_sampling_is_trilinear_between_cell_centres(env):
    e = autogdm.open(env)
    f = e.gas[-1].astype(np.float64)
    c, (ox, oy, oz) = e.grid["cell"], e.grid["origin"]
    # At cell centres the sample is the cell's value; halfway between two, their mean.
    i, j, k = 20, 50, 4
    centre = [ox + (i + 0.5) * c, oy + (j + 0.5) * c, oz + (k + 0.5) * c]
    between = [centre[0] + c / 2, centre[1], centre[2]]
    t = float(e.gas.times[-1])
    got = e.gas.sample(np.array([centre, between]), t)
    assert got[0] == pytest.approx(f[k, j, i], rel=1e-6)
    assert got[1] == pytest.approx((f[k, j, i] + f[k, j, i + 1]) / 2, rel=1e-5)
    w = e.wind.sample([centre], t)
    assert w.shape == (1, 3) and w[0, 0] == pytest.approx(0.5, rel=1e-6)
    with pytest.raises(ValueError):
        e.gas.sample(np.zeros((2, 2)), 0)


def test_missing_and_damaged_files_raise_clear_errors(env, tmp_path):
    with pytest.raises(FileNotFoundError, match="no gas.h5"):
        autogdm.open(tmp_path)
    with pytest.raises(FileNotFoundError, match="no such environment"):
        autogdm.open(tmp_path / "nowhere")
    bad = tmp_path / "truncated"
    shutil.copytree(env, bad)
    data = (bad / "gas.h5").read_bytes()
    (bad / "gas.h5").write_bytes(data[: len(data) // 3])
    with pytest.raises(autogdm.Error, match="gas.h5"):
        autogdm.open(bad)
    (bad / "gas.h5").write_bytes(b"not an HDF5 file at all")
    with pytest.raises(autogdm.Error, match="gas.h5"):
        autogdm.open(bad)


def test_what_crosses_into_cpp_is_checked(env):
    """Issue 35 item 7: NaN points, a NaN time and a wind file given as gas raise Python
    exceptions; nothing reaches the C++ sampler that could crash the interpreter."""
    e = autogdm.open(env)
    for bad in ([[np.nan, 1.0, 1.0]], [[1.0, np.inf, 0.5]]):
        with pytest.raises(ValueError, match="every coordinate must be a finite number"):
            e.gas.sample(np.array(bad), 1.0)
    with pytest.raises(ValueError, match="finite time"):
        e.gas.sample(np.array([[1.0, 1.0, 0.5]]), float("nan"))
    with pytest.raises(ValueError, match="finite time"):
        e.gas.frame_at(float("nan"))
    with pytest.raises(ValueError, match="is a wind file, not a gas file"):
        autogdm.open(env / "wind.h5")
    assert np.isfinite(e.gas.sample(np.array([[1.0, 1.0, 0.5]]), 1.0)).all()
