"""The experiment framework on the REAL trial function (dlomimic.execution.execute): one trial,
run in a spawned worker process, as Table II would. It needs the recorded demonstration (the
session fixture `demo_path` of conftest.py) and costs one full execution; it is skipped while
either is missing. DLOMIMIC_FULL_EXPERIMENT_TESTS=1 also re-runs the trial in this process and
checks that both executors give the identical result (a second full execution)."""
from __future__ import annotations

import json
import os

import pytest

from dlomimic.experiments import TrialCache, paired_specs, run_trials, summarize
from dlomimic.experiments.trials import run_execution_trial

CONTRACT_KEYS = {"constraint_1", "constraint_2", "success", "time_s", "perturbation", "peak_force_n", "status",
                 "seed", "condition"}


@pytest.fixture()
def real_demo(request):
    pytest.importorskip("dlomimic.execution", reason="dlomimic.execution is not there yet")
    try:
        return request.getfixturevalue("demo_path")
    except pytest.FixtureLookupError:
        pytest.skip("no demo_path fixture (the virtual operator's recorded demonstration)")


def test_one_real_trial_through_a_spawned_worker(real_demo, tmp_path):
    specs = paired_specs(real_demo, ["normal"], 1)
    cache = tmp_path / "trials.jsonl"
    (record,) = run_trials(specs, run_execution_trial, cache=cache, workers=2, progress=False)
    result = record["result"]
    assert CONTRACT_KEYS <= set(result), sorted(result)
    assert (result["seed"], result["condition"]) == (0, "normal")
    assert result["success"] == (result["constraint_1"] and result["constraint_2"])
    assert result["time_s"] > 0.0 and result["peak_force_n"] >= 0.0
    assert json.loads(cache.read_text())["result"] == result
    summary = summarize("normal", [result])
    assert summary.constraint_1.successes == int(result["constraint_1"])
    # A second run is served from the cache: no execution.
    assert run_trials(specs, _must_not_run, cache=TrialCache(cache), progress=False)[0]["result"] == result
    if os.environ.get("DLOMIMIC_FULL_EXPERIMENT_TESTS") == "1":
        assert run_trials(specs, run_execution_trial, workers=1, progress=False)[0]["result"] == result


def _must_not_run(spec):
    raise AssertionError(f"trial {spec.key} should have come from the cache")
