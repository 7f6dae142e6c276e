"""Table II's committed trials pinned: one perturbed seed of every row (zero, normal, high and the
position replay) executed in full, as `dlomimic experiment table2` runs a trial, and compared field
by field with its committed line in docs/results/table2_tube/trials.jsonl (constraints, insertion
times and states, time, peak forces of every kind, internal force, grasps, stop reason, ...).

The seeds are chosen so that the pins tell the rows apart: at seed 2 zero and normal miss
constraint 2 and the replay inserts both; at seed 4 high misses constraint 2 where normal inserts
both (the tube-refined axis, the default: Table II's lines with it). A change meant to move these results must re-run the committed lines in the same commit.

The four executions (about 40 s of CPU each) run in two spawned worker processes, as the
experiments' executors run them.
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os

import pytest

from conftest import REPO_ROOT

COMMITTED = REPO_ROOT / "docs" / "results" / "table2_tube" / "trials.jsonl"
#: Table II row -> the seed pinned for it.
PINNED = {"zero": 2, "normal": 2, "high": 4, "replay": 2}
#: What a re-run cannot reproduce: where and how fast it ran.
NOT_OUTCOMES = ("timing", "wall_time_s", "path", "pacing")


def differences(fresh, committed, where: str = "") -> list[str]:
    """Where `fresh` differs from `committed`: every field of a committed dict (nested too, e.g.
    each grasp's) must be in the fresh one with the same value; fields added after the line was
    committed (a grasp's `offset`) are not compared."""
    if isinstance(committed, dict):
        if not isinstance(fresh, dict):
            return [f"{where or 'result'}: {fresh!r}, committed a dict"]
        return [problem for key in sorted(committed) for problem in (
            [f"{where}{key}: missing"] if key not in fresh else differences(fresh[key], committed[key], f"{where}{key}."))]
    if isinstance(committed, list):
        if not isinstance(fresh, list) or len(fresh) != len(committed):
            return [f"{where.rstrip('.')}: {fresh!r}, committed {committed!r}"]
        return [problem for i, (a, b) in enumerate(zip(fresh, committed))
                for problem in differences(a, b, f"{where.rstrip('.')}[{i}].")]
    return [] if fresh == committed and isinstance(fresh, bool) == isinstance(committed, bool) else [
        f"{where.rstrip('.')}: {fresh!r}, committed {committed!r}"]


@pytest.fixture(scope="module")
def pinned(demo_path):
    """[(spec, committed result, fresh result)] for PINNED, executed in worker processes."""
    from dlomimic.experiments import TrialCache
    from dlomimic.experiments.trials import paired_specs, run_execution_trial

    records = TrialCache(COMMITTED).records
    specs = []
    for condition, seed in PINNED.items():
        (spec,) = paired_specs(demo_path, [condition], 1, first_seed=seed)
        committed = records.get(spec.key)
        assert committed is not None, (
            f"docs/results/table2_tube/trials.jsonl holds no line for {spec.key}: this build's seed-0 "
            "demonstration is not the one Table II was run on (the committed Table II is stale, or the "
            "virtual operator changed)")
        specs.append((spec, committed["result"]))
    workers = min(2, len(os.sched_getaffinity(0)), len(specs))
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        fresh = list(pool.map(run_execution_trial, [spec for spec, _ in specs]))
    return [(spec, committed, result) for (spec, committed), result in zip(specs, fresh)]


def test_the_pinned_seeds_tell_the_rows_apart():
    """The pins discriminate: their committed outcomes differ between the rows they would be
    confused with (a replay that ran the admittance, a high that ran normal's gains)."""
    from dlomimic.experiments import TrialCache

    lines = {}
    for record in TrialCache(COMMITTED).records.values():
        result = record["result"]
        lines[(result["condition"], result["seed"])] = (result["constraint_1"], result["constraint_2"])
    assert lines[("zero", 2)] == lines[("normal", 2)] == (True, False)
    assert lines[("replay", 2)] == (True, True)
    assert lines[("high", 4)] == (True, False) and lines[("normal", 4)] == (True, True)


@pytest.mark.parametrize("condition", list(PINNED))
def test_a_full_execution_reproduces_its_committed_trial_line(pinned, condition):
    """Every outcome field of the committed line, to the last bit (floats round-trip through JSON
    exactly), nested fields included; fields the committed line predates are not compared."""
    ((spec, committed, result),) = [item for item in pinned if item[0].condition == condition]
    assert (result["condition"], result["seed"]) == (condition, PINNED[condition])
    differing = differences(result, {k: v for k, v in committed.items() if k not in NOT_OUTCOMES})
    assert not differing, f"{spec}: fields differing from the committed line: {differing}"
    # The line pins at least Table II's figures and the force figures of every kind.
    assert {"constraint_1", "constraint_2", "constraint_2_time_s", "time_s", "peak_force", "peak_force_by_kind",
            "peak_force_total", "internal_force_peak", "grasps", "reason", "states_reached"} <= set(committed)
