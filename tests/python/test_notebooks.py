"""Every notebooks/*.ipynb runs headless (nbclient) on the tiny budget, and none is committed with outputs.

The kernel is this interpreter (.venv/bin/python, the project installed): a kernelspec for it is
written to a temporary JUPYTER_PATH, so the system's `python3` kernel (another interpreter) is
never used. The demonstration is synthetic (synthetic_demo.py: the paper's grasp sequence),
and the trials use the cheap trial double: the real execution costs minutes per trial.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import nbformat
import pytest

from synthetic_demo import synthetic_demonstration

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
TESTS = Path(__file__).resolve().parent


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS] == ["01_reproduce_table2.ipynb", "02_parameter_study.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_has_no_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    nbformat.validate(notebook)
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name} cell {index} has outputs"


EXPECTED_CSV = {"01_reproduce_table2": ("table2/table2.csv", 4), "02_parameter_study": ("sweep/sweep.csv", 4)}


@pytest.fixture(scope="module")
def notebook_environment(tmp_path_factory):
    root = tmp_path_factory.mktemp("notebooks")
    synthetic_demonstration().save(root / "demo.h5")
    kernels = root / "jupyter" / "kernels" / "dlomimic-venv"
    kernels.mkdir(parents=True)
    (kernels / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "dlomimic (.venv)", "language": "python"}))
    return root


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_on_the_tiny_budget(path, notebook_environment, monkeypatch):
    from nbclient import NotebookClient

    root = notebook_environment
    out = root / path.stem
    monkeypatch.setenv("JUPYTER_PATH", str(root / "jupyter"))
    monkeypatch.setenv("PYTHONPATH", str(TESTS))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_BUDGET", "tiny")
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_DEMO", str(root / "demo.h5"))
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_OUT", str(out))
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_TRIAL_FUNCTION", "experiment_trial_double:wall_insertion_trial")
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, kernel_name="dlomimic-venv", timeout=120,
                   resources={"metadata": {"path": str(root)}}).execute()
    table, rows = EXPECTED_CSV[path.stem]
    assert len((out / table).read_text().splitlines()) == rows + 1  # header + one row per condition / point
    pngs = list(out.rglob("*.png"))
    assert pngs and all(p.read_bytes()[:4] == b"\x89PNG" for p in pngs)
