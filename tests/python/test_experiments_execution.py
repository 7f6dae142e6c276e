"""The experiment framework on the REAL trial function (dlomimic.execute):

- Table II's seed-0 `normal` trial of the recorded demonstration, run in a spawned worker process,
  gives the committed trial line (docs/results/table2_tube/trials.jsonl, computed by another
  process in another session) field by field; its cached record serves a second run;
- a short real execution (the first 10 s of robot time: the left arm's look, grasp and carry)
  gives the identical result run in this process and in a spawned worker."""
from __future__ import annotations

import dataclasses
import json
import os

import pytest

from conftest import REPO_ROOT
from dlomimic.execution import simulated as execution
from dlomimic.experiments import TrialCache, paired_specs, run_trials, summarize
from dlomimic.experiments.trials import normalize_result, run_execution_trial

COMMITTED = REPO_ROOT / "docs" / "results" / "table2_tube" / "trials.jsonl"
# Wall-clock measurements of a run: the only fields of a result that differ between two runs.
WALL_CLOCK_FIELDS = {"timing", "wall_time_s"}
SHORT_RUN_S = 10.0  # [s] of robot time
needs_two_cores = pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs 2 cores for a worker pool")


def deterministic(result: dict) -> dict:
    return {k: v for k, v in result.items() if k not in WALL_CLOCK_FIELDS}


def assert_holds_the_committed(got, committed, where: str) -> None:
    """got equals committed to the last bit in every key the committed value has (a line written
    before a field was added to the result lacks it, in a nested dict too)."""
    if isinstance(committed, dict):
        assert isinstance(got, dict), where
        for key in committed:
            assert key in got, f"{where}.{key}"
            assert_holds_the_committed(got[key], committed[key], f"{where}.{key}")
    elif isinstance(committed, list):
        assert isinstance(got, list) and len(got) == len(committed), where
        for i, (g, c) in enumerate(zip(got, committed)):
            assert_holds_the_committed(g, c, f"{where}[{i}]")
    else:
        assert got == committed, f"{where}: {got!r} != committed {committed!r}"


@needs_two_cores
def test_one_real_trial_through_a_spawned_worker_is_the_committed_trial_line(demo_path, tmp_path):
    specs = paired_specs(demo_path, ["normal"], 1)
    committed = TrialCache(COMMITTED).records.get(specs[0].key)
    assert committed is not None, ("docs/results/table2_tube/trials.jsonl holds no line of this build's seed-0 "
                                   "demonstration: the committed Table II is stale")
    cache = tmp_path / "trials.jsonl"
    (record,) = run_trials(specs, run_execution_trial, cache=cache, workers=2)
    result, expected = record["result"], committed["result"]
    assert (result["seed"], result["condition"]) == (0, "normal")
    assert_holds_the_committed(deterministic(result), deterministic(expected), "result")
    assert json.loads(cache.read_text())["result"] == result
    summary = summarize("normal", [result])
    assert summary.constraint_1.successes == int(expected["constraint_1"])
    # A second run is served from the cache: no execution.
    assert run_trials(specs, _must_not_run, cache=TrialCache(cache))[0]["result"] == result


def short_execution_trial(spec) -> dict:
    """run_execution_trial cut to the first SHORT_RUN_S of robot time (it ends with `timeout`)."""
    result = execution.execute(spec.demo, spec.execution_condition, spec.seed, perturbation=spec.perturbation_model(),
                               control=spec.control_options(),
                               run=dataclasses.replace(spec.run_options(), timeout=SHORT_RUN_S))
    return normalize_result(result.to_dict(), spec)


@needs_two_cores
def test_a_real_execution_gives_the_same_result_in_this_process_and_in_a_worker(demo_path):
    specs = paired_specs(demo_path, ["normal"], 1)
    (serial,) = run_trials(specs, short_execution_trial, workers=1)
    (worker,) = run_trials(specs, short_execution_trial, workers=2)
    # A real run, cut short: the timeout ended it after the left arm located the tube and grasped it.
    assert serial["result"]["reason"] == "timeout", serial["result"]["message"]
    assert [g["arm"] for g in serial["result"]["grasps"]] == ["left"]
    assert deterministic(worker["result"]) == deterministic(serial["result"])


def _must_not_run(spec):
    raise AssertionError(f"trial {spec.key} should have come from the cache")
