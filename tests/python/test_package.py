import subprocess
import sys

import pytest

import dlomimic


def test_version_matches_the_version_file(repo_root):
    assert dlomimic.__version__ == (repo_root / "VERSION").read_text().strip()


@pytest.mark.parametrize("name, builtin", [
    ("ParameterError", ValueError),
    ("InvalidSample", ValueError),
    ("SafetyError", RuntimeError),
    ("SimulationError", RuntimeError),
    ("RobotError", RuntimeError),
])
def test_errors_are_dlomimic_errors_and_builtins(name, builtin):
    cls = getattr(dlomimic, name)
    assert issubclass(cls, dlomimic.Error)
    assert issubclass(cls, builtin)


def test_cli_help_lists_the_subcommands():
    out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert "bench" in out
