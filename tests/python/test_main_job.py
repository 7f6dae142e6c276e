"""The main job (`dlomimic run`, `dlomimic.main_job`): its executions in worker processes give the
committed Table II results."""
from __future__ import annotations

import json
import os

import pytest

from conftest import REPO_ROOT

COMMITTED = REPO_ROOT / "docs" / "results" / "table2_tube" / "trials.jsonl"


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs 2 cores for a worker pool")
def test_executions_in_worker_processes_equal_the_committed_trial(demo_path, tmp_path):
    """`workers=2` runs the execution in a spawned process; its result must be the trial line that
    Table II's run committed for the same demonstration content, condition and seed (computed by
    another process, in another session): constraints, time and peak force to the last bit."""
    from dlomimic.experiments import TrialCache
    from dlomimic.experiments.trials import paired_specs
    from dlomimic.main_job import main_job

    key = paired_specs(demo_path, ["zero"], 1)[0].key
    committed = TrialCache(COMMITTED).records.get(key)
    assert committed is not None, ("docs/results/table2_tube/trials.jsonl holds no line of this build's seed-0 "
                                   "demonstration: the committed Table II is stale")
    summary = main_job(tmp_path / "out", seed=0, demo=demo_path, conditions=("zero",), workers=2)
    (result,) = summary["results"]
    expected = committed["result"]
    for field in ("constraint_1", "constraint_2", "time_s", "peak_force", "reason", "states_reached"):
        assert result[field] == expected[field], field
    assert json.loads((tmp_path / "out" / "table2.json").read_text())["results"][0]["time_s"] == expected["time_s"]
    assert (tmp_path / "out" / "execution_zero.h5").exists()
