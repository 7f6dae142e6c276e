"""Every examples/*.py runs to completion with `--out DIR --quick` (the README's convention)."""
import subprocess
import sys

import pytest

from conftest import REPO_ROOT

EXAMPLES = sorted((REPO_ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert EXAMPLES


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.name for e in EXAMPLES])
def test_example_runs(example, tmp_path):
    result = subprocess.run([sys.executable, str(example), "--out", str(tmp_path), "--quick"],
                            capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    # Whatever an example writes goes to --out, nothing to the working directory.
    assert not (tmp_path / "out").exists()
