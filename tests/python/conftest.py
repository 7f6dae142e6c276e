from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def demo_recording(tmp_path_factory):
    """One virtual-operator demonstration (dlomimic.simulation.operator, seed 0) recorded once per test
    session: the DemonstrationResult (path, duration, wall_time, constraints, events, file_size)."""
    from dlomimic.simulation.operator import record_demonstration

    path = tmp_path_factory.mktemp("demo") / "demo.h5"
    return record_demonstration(path, seed=0)


@pytest.fixture(scope="session")
def demo_path(demo_recording) -> Path:
    """Path of the session's virtual-operator demonstration HDF5 file (recorded once, reused by
    every test that needs a demonstration)."""
    return Path(demo_recording.path)
