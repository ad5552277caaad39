"""Fixtures of the Python package's tests (run by ctest: tests/CMakeLists.txt, test Python.Package).

PYTHONPATH holds build/python and AUTOGDM_SOURCE the source tree; the environments are the
synthetic room of benchmark/sim/synthetic_environment.hpp (a known field, no CFD)."""
import os
import pathlib

import pytest

import autogdm

SOURCE = pathlib.Path(os.environ.get("AUTOGDM_SOURCE", pathlib.Path(__file__).parents[2]))


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """Two synthetic environments, one with its wall, one without."""
    root = tmp_path_factory.mktemp("dataset")
    autogdm.synthetic_environment(root / "room-a", frames=11)
    autogdm.synthetic_environment(root / "room-b", width=8, height=6, frames=6, wall=False)
    return root


@pytest.fixture(scope="session")
def env(dataset):
    return dataset / "room-a"


@pytest.fixture(scope="session")
def ecoli_py():
    return SOURCE / "examples" / "python" / "ecoli_controller.py"
