"""Every notebooks/*.ipynb runs headless (nbclient) on the tiny budget, and none is committed with outputs.

The kernel is the one the committed notebooks name, "dlomimic": here this interpreter
(.venv/bin/python, the project installed), registered in a temporary JUPYTER_PATH as `make
notebook` registers it in .venv, so the system's `python3` kernel (another interpreter) is never
used. The demonstration is synthetic (synthetic_demo.py: the paper's grasp sequence),
and the trials use the cheap trial double: the real execution costs minutes per trial.
"""
from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import pytest

from synthetic_demo import synthetic_demonstration

REPO = Path(__file__).resolve().parents[2]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
TESTS = Path(__file__).resolve().parent


def test_there_are_notebooks():
    assert [p.name for p in NOTEBOOKS] == ["01_reproduce_table2.ipynb", "02_parameter_study.ipynb", "03_tuning.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_has_no_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    nbformat.validate(notebook)
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name} cell {index} has outputs"


def _finished_trials(study_json: Path) -> int:
    """The trials of the committed study that are finished (03_tuning writes one row for each)."""
    return sum(t["state"] in ("COMPLETE", "PRUNED", "FAIL") for t in json.loads(study_json.read_text())["trials"])


EXPECTED_CSV = {"01_reproduce_table2": ("table2/table2.csv", 4), "02_parameter_study": ("sweep/sweep.csv", 4),
                "03_tuning": ("tuning_trials.csv", _finished_trials(REPO / "docs/results/tuning/study.json"))}


@pytest.fixture(scope="module")
def notebook_environment(tmp_path_factory):
    root = tmp_path_factory.mktemp("notebooks")
    synthetic_demonstration().save(root / "demo.h5")
    kernels = root / "jupyter" / "kernels" / "dlomimic"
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
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_RESULTS", str(REPO / "docs/results/tuning"))  # 03_tuning: the committed study
    monkeypatch.setenv("DLOMIMIC_NOTEBOOK_TRIAL_FUNCTION", "experiment_trial_double:wall_insertion_trial")
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=120, resources={"metadata": {"path": str(root)}}).execute()
    table, rows = EXPECTED_CSV[path.stem]
    assert len((out / table).read_text().splitlines()) == rows + 1  # header + one row per condition / point
    pngs = list(out.rglob("*.png"))
    assert pngs and all(p.read_bytes()[:4] == b"\x89PNG" for p in pngs)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_notebook_names_the_project_kernel_and_its_runtime(path):
    notebook = nbformat.read(path, as_version=4)
    assert notebook.metadata.kernelspec == {"display_name": "dlomimic (.venv)", "language": "python",
                                            "name": "dlomimic"}
    intro = notebook.cells[0].source
    assert re.search(r"\*\*about \d+(-\d+)? minutes\*\*", intro) and 'BUDGET = "tiny"' in intro, intro


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_paths_resolve_from_the_repository_root(path, tmp_path):
    """The parameter cell, run where Jupyter runs it (notebooks/) with no environment set."""
    notebook = nbformat.read(path, as_version=4)
    cell = notebook.cells[1].source
    env = {k: v for k, v in os.environ.items() if not k.startswith("DLOMIMIC_NOTEBOOK")}
    code = cell + "\nprint(DEMO); print(OUT); print(BUDGET)"
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO / "notebooks", env=env, capture_output=True,
                         text=True, check=True).stdout.splitlines()
    assert out[:3] == [str(REPO.resolve() / "results" / "demo.h5"), str(REPO.resolve() / "results" / "notebooks"),
                       "full"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def notebook_recipe(args: str) -> str:
    """The commands `make notebook NOTEBOOK_ARGS=args` runs after its set-up, as make prints them
    (-n: nothing is run; -o setup: the set-up, which would rebuild _core under the running suite,
    is left out)."""
    return subprocess.run(["make", "-s", "-n", "-o", "setup", "notebook", f"NOTEBOOK_ARGS={args}"], cwd=REPO,
                          capture_output=True, text=True, check=True).stdout


def test_make_notebooks_commands_start_jupyter_with_the_project_kernel():
    """The commands of `make notebook` (without its set-up: the suite runs on a set-up tree), run as
    a user runs them (headless): the server lists the kernel "dlomimic", whose interpreter is this
    project's .venv/bin/python."""
    port, token = _free_port(), "dlomimic-test"
    args = f"--no-browser --port={port} --ip=127.0.0.1 --NotebookApp.token={token}"
    recipe = notebook_recipe(args)
    assert ".venv/bin/python -m ipykernel install --sys-prefix --name dlomimic" in recipe, recipe
    assert "jupyter-notebook" in recipe and "cmake" not in recipe and "pip install" not in recipe, recipe
    process = subprocess.Popen(["bash", "-euo", "pipefail", "-c", recipe], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        specs, deadline = None, time.monotonic() + 180
        while specs is None and time.monotonic() < deadline and process.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/kernelspecs?token={token}", timeout=5) as r:
                    specs = json.load(r)
            except OSError:
                time.sleep(0.5)
        assert specs is not None, process.stdout.read() if process.poll() is not None else "no server"
        kernel = specs["kernelspecs"]["dlomimic"]["spec"]
        assert kernel["display_name"] == "dlomimic (.venv)"
        assert Path(kernel["argv"][0]) == REPO / ".venv" / "bin" / "python"
    finally:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(timeout=30)
