"""The experiment framework (dlomimic.experiments) with a cheap deterministic trial function
(experiment_trial_double.wall_insertion_trial: the real HapticPrimitive against a perturbed floor);
the real `execute` runs in test_experiments_execution.py only."""
from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.stats

import dlomimic
from child_signals import default_sigint
from dlomimic.experiments import (ExperimentError, TrialCache, TrialSpec, TruncatedCacheWarning,
                                  admittance_params, paired_specs, resolve_grid, run_robustness, run_sweep,
                                  run_table2, run_trials, summarize, time_warp, wilson_interval)
from dlomimic.experiments.cache import record_line
from dlomimic.experiments.stats import mcnemar_exact, quartiles, wilcoxon_signed_rank
from dlomimic.figures import plot_fig7, read_primitive_log
from dlomimic.cli.text import scaled_value as resolve_value
from dlomimic import ParameterError

import experiment_trial_double
from experiment_trial_double import wall_insertion_trial
from figure_data import assert_written, cell, errorbars_of, spy_on_figures
from dlomimic.execution.options import ControlOptions, RunOptions
from dlomimic.execution.perturbation import PerturbationModel
from dlomimic.experiments.trials import TrialOptions

TESTS = Path(__file__).resolve().parent
SHA = "0" * 64  # a fixed demo digest: the trial double does not read the demonstration



def _fake_demo(path, content: bytes = b"demo") -> None:
    """A stand-in demonstration for the trial doubles, which never read it: an HDF5 file (the
    trial key digests its content, `demo_digest`) holding `content`."""
    import h5py

    with h5py.File(path, "w") as f:
        f.create_dataset("content", data=np.frombuffer(content, dtype=np.uint8))

def specs(n=6, conditions=("zero", "normal", "high", "replay"), **overrides):
    return paired_specs("demo.h5", conditions, n, demo_sha256=SHA, **overrides)


def results_of(records):
    return [r["result"] for r in records]


# --- statistics -----------------------------------------------------------------------------------

@pytest.mark.parametrize("successes,trials", [(0, 1), (1, 1), (0, 20), (7, 20), (19, 20), (20, 20), (3, 2 * 17)])
def test_wilson_interval_matches_scipy(successes, trials):
    expected = scipy.stats.binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="wilson")
    low, high = wilson_interval(successes, trials)
    assert low == pytest.approx(expected.low, abs=1e-12)
    assert high == pytest.approx(expected.high, abs=1e-12)


def test_wilson_interval_closed_forms():
    # At 0 successes the upper end is z^2 / (n + z^2); at n it is the mirror image.
    z = 1.959963984540054
    assert wilson_interval(0, 20) == (0.0, pytest.approx(z * z / (20 + z * z), abs=1e-12))
    assert wilson_interval(20, 20) == (pytest.approx(20 / (20 + z * z), abs=1e-12), 1.0)
    low, high = wilson_interval(10, 20)
    assert (low + high) / 2 == pytest.approx(0.5, abs=1e-12)  # symmetric at p = 1/2
    low90, high90 = wilson_interval(10, 20, confidence=0.90)
    assert low < low90 < high90 < high


def test_wilson_interval_rejects_bad_input():
    with pytest.raises(dlomimic.ParameterError, match=r"trials must be an int >= 1; got 0"):
        wilson_interval(0, 0)
    with pytest.raises(dlomimic.ParameterError, match=r"successes must be an int in \[0, 5\]; got 6"):
        wilson_interval(6, 5)
    with pytest.raises(dlomimic.ParameterError, match=r"confidence must be in \(0, 1\); got 1.5"):
        wilson_interval(1, 5, confidence=1.5)


def test_summarize_against_independent_computation():
    results = [{"constraint_1": c1, "constraint_2": c2, "time_s": t, "peak_force_n": f, "status": s, "seed": i}
               for i, (c1, c2, t, f, s) in enumerate([(True, True, 10.0, 3.0, "ok"), (True, False, 12.0, 5.0, "ok"),
                                                      (False, False, 20.0, 9.0, "timeout")])]
    s = summarize("normal", results)
    assert (s.constraint_1.successes, s.constraint_2.successes, s.success.successes) == (2, 1, 1)
    assert s.constraint_1.rate == pytest.approx(2 / 3)
    assert (s.constraint_1.low, s.constraint_1.high) == wilson_interval(2, 3)
    assert s.time_mean_s == pytest.approx(14.0)
    assert s.time_std_s == pytest.approx(np.std([10.0, 12.0, 20.0], ddof=1))
    assert (s.peak_force_mean_n, s.peak_force_max_n) == (pytest.approx(17 / 3), 9.0)
    assert dict(s.statuses) == {"ok": 2, "timeout": 1}
    assert math.isnan(summarize("one", results[:1]).time_std_s)
    with pytest.raises(dlomimic.ParameterError, match=r"trial 0 of group 'x' has no 'time_s'"):
        summarize("x", [{"constraint_1": True, "constraint_2": True, "peak_force_n": 1.0}])


# --- trial specifications -------------------------------------------------------------------------

def test_paired_specs_share_seeds_across_conditions():
    table = specs(5)
    assert len(table) == 20
    seeds = {c: [s.seed for s in table if s.condition == c] for c in ("zero", "normal", "high", "replay")}
    assert all(v == [0, 1, 2, 3, 4] for v in seeds.values())
    # Paired: the trial double's perturbation depends on the seed only.
    perturbations = {c: [wall_insertion_trial(s)["perturbation"] for s in table if s.condition == c] for c in seeds}
    assert perturbations["zero"] == perturbations["normal"] == perturbations["replay"]
    assert len({json.dumps(p) for p in perturbations["zero"]}) == 5


def test_trial_spec_validation_names_the_field():
    with pytest.raises(dlomimic.ParameterError, match=r"condition must be one of zero, normal, high, replay; got 'low'"):
        TrialSpec(demo="d", condition="low", seed=0)
    with pytest.raises(dlomimic.ParameterError, match=r"seed must be a non-negative int; got -1"):
        TrialSpec(demo="d", condition="zero", seed=-1)
    with pytest.raises(dlomimic.ParameterError, match=r"unknown admittance parameter 'stiffness'"):
        TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(control=ControlOptions(params={"stiffness": 1.0})))
    with pytest.raises(dlomimic.ParameterError, match=r"^PerturbationModel.base_error must be finite and >= 0, got -0.1$"):
        TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(perturbation=PerturbationModel(base_error=-0.1)))
    with pytest.raises(dlomimic.ParameterError, match=r"^PerturbationModel.direction must be one of box, radial, x, y, x\+, x-; "
                                                      r"got 'up'$"):
        TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(perturbation=PerturbationModel(direction="up")))
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.carry must be one of relative, absolute, height; got 'x'$"):
        TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(control=ControlOptions(carry="x")))
    with pytest.raises(dlomimic.ParameterError, match=r"trials must be an int >= 1; got 0"):
        paired_specs("d", ["zero"], 0, demo_sha256=SHA)
    with pytest.raises(dlomimic.ParameterError, match=r"cannot read the demonstration '/nonexistent.h5'"):
        paired_specs("/nonexistent.h5", ["zero"], 1)


def test_key_ignores_paths_but_not_overrides():
    a = TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA, record="x.h5")
    b = TrialSpec(demo="/elsewhere/b.h5", condition="normal", seed=3, demo_sha256=SHA)
    assert a.key == b.key
    assert a.key != TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256="1" * 64).key
    assert a.key != TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA, options=TrialOptions(control=ControlOptions(params={"k": 400.0}))).key
    assert TrialSpec.from_dict(json.loads(json.dumps(a.to_dict()))) == a


def test_error_direction_is_part_of_the_key_and_reaches_execute(monkeypatch, tmp_path):
    from dlomimic.execution import simulated as execution
    from dlomimic.experiments import trials

    assert trials.ERROR_DIRECTIONS == execution.ERROR_DIRECTIONS
    assert trials.CARRY_MODES == execution.CARRY_MODES
    paper = TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA)
    assert "error_direction" not in paper.key and json.loads(paper.key)["base_error"] is None  # Table II's keys
    plain = TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA,
                      options=TrialOptions(perturbation=PerturbationModel(base_error=0.02)))
    assert json.loads(plain.key)["error_direction"] == "box"  # a base error of its own comes with its shape
    keys = {TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA, options=TrialOptions(perturbation=PerturbationModel(base_error=0.02, direction=d))).key for d in execution.ERROR_DIRECTIONS}
    assert len(keys) == len(execution.ERROR_DIRECTIONS) and plain.key in keys
    carried = {TrialSpec(demo="a.h5", condition="normal", seed=3, demo_sha256=SHA, options=TrialOptions(perturbation=PerturbationModel(base_error=0.02), control=ControlOptions(carry=c))).key
               for c in execution.CARRY_MODES}
    assert len(carried | {plain.key}) == len(execution.CARRY_MODES)  # relative is the default carry: the same trial
    calls = []

    class Result:
        reason = dlomimic.RunReason.done

        def to_dict(self):
            return {"constraint_1": True, "constraint_2": False, "time_s": 1.0, "peak_force": 2.0, "reason": "done"}

    def fake_execute(demo, condition, seed, **options):
        calls.append((condition, seed, options))
        return Result()

    monkeypatch.setattr(execution, "execute", fake_execute)
    out = trials.run_execution_trial(TrialSpec(demo="a.h5", condition="replay", seed=4, options=TrialOptions(perturbation=PerturbationModel(base_error=0.03, direction="x"), control=ControlOptions(carry="absolute"))))
    assert out["success"] is False and out["condition"] == "replay"
    condition, seed, options = calls[-1]
    assert (condition, seed, options["perturbation"].base_error, options["perturbation"].direction,
            options["control"].carry, options["control"].replay) == ("normal", 4, 0.03, "x", "absolute", True)
    trials.run_execution_trial(plain)
    # execute's own defaults
    assert calls[-1][2]["perturbation"] == dlomimic.PerturbationModel(base_error=0.02)
    assert calls[-1][2]["control"] == dlomimic.ControlOptions()

    seen = []

    def recorder(spec):
        seen.append(spec.perturbation_model().direction)
        return wall_insertion_trial(spec)

    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")
    run_robustness(demo, tmp_path / "r", magnitudes=[0.01], conditions=["normal"], trials=2,
                   trial_function=recorder, direction="x")
    assert seen == ["x", "x"]
    with pytest.raises(dlomimic.ParameterError, match=r"direction must be one of box, radial, x, y, x\+, x-; got 'z'"):
        run_robustness(demo, tmp_path / "r", direction="z", trial_function=recorder)


def test_overrides_build_the_core_objects():
    spec = TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(control=ControlOptions(params={"k": 200.0}, time_warp={"p_tau": 5.0})))
    params = admittance_params(spec)
    paper = dlomimic.AdmittanceParams.paper("zero")
    assert (params.k, params.m, params.d, params.p_k, params.p_d) == (200.0, paper.m, paper.d, 0.0, 0.0)
    assert params.k_min == pytest.approx(20.0)  # the documented default 0.1 k follows k
    warp = time_warp(spec)
    assert (warp.p_tau, warp.delta_tau, warp.delta_tau_min) == (5.0, 1.2, 0.2)
    assert admittance_params(TrialSpec(demo="d", condition="zero", seed=0)) is None


def test_sweep_values_absolute_and_scaled():
    # The command line's text: a number or a factor of the base value.
    assert resolve_value("p_k", "x0.5", 1000.0) == 500.0
    assert resolve_value("p_k", "*2", 1000.0) == 2000.0
    assert resolve_value("p_k", "250", 1000.0) == 250.0
    with pytest.raises(dlomimic.ParameterError, match=r"value 'fast' for parameter p_k is neither a number"):
        resolve_value("p_k", "fast", 1000.0)
    # The library takes numbers only.
    names, grids = resolve_grid([("p_k", [500.0, 2000]), ("p_tau", [10.0, 20.0])], "normal")
    assert names == ["p_k", "p_tau"] and grids == [[500.0, 2000.0], [10.0, 20.0]]
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^sweep parameter 'p_k': every value must be a finite number, got \['x2'\]$"):
        resolve_grid([("p_k", ["x2"])])
    with pytest.raises(dlomimic.ParameterError, match=r"unknown sweep parameter 'q'; valid: m, d, k"):
        resolve_grid([("q", [1.0])])
    with pytest.raises(dlomimic.ParameterError, match=r"one or two parameters .* got 3"):
        resolve_grid([("m", [1.0]), ("d", [1.0]), ("k", [1.0])])


# --- executors and cache --------------------------------------------------------------------------

def test_results_identical_across_local_workers():
    table = specs(3)
    serial = results_of(run_trials(table, wall_insertion_trial, workers=1))
    parallel = results_of(run_trials(table, wall_insertion_trial, workers=2))
    assert serial == parallel
    assert [r["seed"] for r in serial] == [s.seed for s in table]
    assert [r["condition"] for r in serial] == [s.condition for s in table]


def test_results_identical_on_a_local_dask_cluster():
    distributed = pytest.importorskip("distributed")
    import cloudpickle

    # Dask workers do not have tests/python on sys.path: ship the double by value.
    cloudpickle.register_pickle_by_value(experiment_trial_double)
    try:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                      dashboard_address=None) as cluster:
            table = specs(3)
            on_dask = results_of(run_trials(table, wall_insertion_trial, scheduler=cluster.scheduler_address))
    finally:
        cloudpickle.unregister_pickle_by_value(experiment_trial_double)
    assert on_dask == results_of(run_trials(table, wall_insertion_trial, workers=1))


def test_executor_arguments_are_checked():
    with pytest.raises(dlomimic.ParameterError, match=r"workers must be an int >= 1; got 0"):
        run_trials(specs(1), wall_insertion_trial, workers=0)
    with pytest.raises(dlomimic.ParameterError, match=r"scheduler must be an address like tcp://HOST:PORT; got 'localhost'"):
        run_trials(specs(1), wall_insertion_trial, scheduler="localhost")


class Flaky:
    """Counts calls; raises on one seed (a crash in the middle of a run)."""

    def __init__(self, fail_seed=None):
        self.calls, self.fail_seed = [], fail_seed

    def __call__(self, spec):
        self.calls.append((spec.condition, spec.seed))
        if spec.seed == self.fail_seed:
            raise RuntimeError("simulated crash")
        return wall_insertion_trial(spec)


def test_interrupted_run_resumes_without_redoing_finished_trials(tmp_path):
    table = specs(4, conditions=("zero", "normal"))
    cache = tmp_path / "trials.jsonl"
    flaky = Flaky(fail_seed=2)
    with pytest.raises(ExperimentError, match=r"trial zero seed 2 .* failed: RuntimeError: simulated crash"):
        run_trials(table, flaky, cache=cache)
    assert len(cache.read_text().splitlines()) == 4  # seeds 0 and 1 of both conditions survived
    again = Flaky()
    resumed = run_trials(table, again, cache=cache)
    assert again.calls == [("zero", 2), ("normal", 2), ("zero", 3), ("normal", 3)]
    assert results_of(resumed) == results_of(run_trials(table, wall_insertion_trial))
    third = Flaky()
    run_trials(table, third, cache=cache)
    assert third.calls == []
    lines = [json.loads(line) for line in cache.read_text().splitlines()]
    assert sorted((l["condition"], l["seed"]) for l in lines) == sorted((s.condition, s.seed) for s in table)
    assert all({"perturbation", "constraint_1", "constraint_2", "time_s"} <= set(l["result"]) for l in lines)


def test_an_interrupted_session_is_no_outcome_and_stops_the_run(tmp_path, monkeypatch):
    """Ctrl-C or SIGTERM during an execution: run_plan ends the session with reason `interrupted`
    (a robot stops cleanly), but the trial has no outcome: nothing is stored for it and the run
    stops with what finished before kept."""
    from types import SimpleNamespace

    from dlomimic.execution import simulated as execution
    from dlomimic.experiments.executors import TrialsInterrupted
    from dlomimic.experiments.trials import run_execution_trial

    def execute(demo, condition, seed, **options):
        if seed == 1:
            return SimpleNamespace(reason=dlomimic.RunReason.interrupted, time_s=2.0)
        return SimpleNamespace(reason=dlomimic.RunReason.done, time_s=100.0,
                               to_dict=lambda: {"constraint_1": True, "constraint_2": True, "time_s": 100.0,
                                                "peak_force": 5.0, "reason": "done"})

    monkeypatch.setattr(execution, "execute", execute)
    cache = tmp_path / "trials.jsonl"
    with pytest.raises(TrialsInterrupted):
        run_trials(specs(3, conditions=("normal",)), run_execution_trial, cache=cache)
    assert [json.loads(line)["seed"] for line in cache.read_text().splitlines()] == [0]


def test_truncated_last_line_is_dropped_with_a_warning(tmp_path):
    table = specs(2, conditions=("normal",))
    cache = tmp_path / "trials.jsonl"
    run_trials(table, wall_insertion_trial, cache=cache)
    data = cache.read_bytes()
    cache.write_bytes(data[: len(data) - 25])  # a kill in the middle of the second write
    with pytest.warns(TruncatedCacheWarning, match=r"line 2 is incomplete"):
        loaded = TrialCache(cache)
    assert len(loaded) == 1
    assert cache.read_bytes() == data[: data.index(b"\n") + 1]  # cut back to the last complete line
    calls = Flaky()
    run_trials(table, calls, cache=loaded)
    assert calls.calls == [("normal", 1)]
    assert len(TrialCache(cache)) == 2


def test_a_read_only_cache_leaves_a_write_in_progress_alone(tmp_path):
    """A report of a running study reads its file: the incomplete last line (a write in progress)
    is neither loaded nor cut, and a read-only cache refuses to append."""
    table = specs(2, conditions=("normal",))
    cache = tmp_path / "trials.jsonl"
    run_trials(table, wall_insertion_trial, cache=cache)
    partial = cache.read_bytes()[:-25]
    cache.write_bytes(partial)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loaded = TrialCache(cache, read_only=True)
    assert len(loaded) == 1 and cache.read_bytes() == partial
    with pytest.raises(ExperimentError, match="read-only"):
        loaded.append(table[1], {"constraint_1": True}, 1.0)
    assert cache.read_bytes() == partial


def test_a_cache_past_its_part_size_continues_in_the_next_part(tmp_path):
    """Lines that would take a file past `part_bytes` start trials.2.jsonl, trials.3.jsonl ...; the
    cache reads every part, no part exceeds the limit (unless one line alone does), a torn last
    line is cut in the last part only, and a bad line in an earlier part is an error."""
    table = specs(6, conditions=("normal",))
    cache = tmp_path / "trials.jsonl"
    line = len(record_line(table[0], wall_insertion_trial(table[0]), 1.0))
    small = TrialCache(cache, part_bytes=int(2.5 * line))
    run_trials(table, wall_insertion_trial, cache=small)
    parts = small.parts()
    assert [p.name for p in parts] == ["trials.jsonl", "trials.2.jsonl", "trials.3.jsonl"]
    assert all(p.stat().st_size <= 2.5 * line for p in parts)
    assert [len(p.read_text().splitlines()) for p in parts] == [2, 2, 2]
    assert set(TrialCache(cache).records) == {s.key for s in table}
    whole = parts[-1].read_bytes()
    parts[-1].write_bytes(whole[:-25])
    with pytest.warns(TruncatedCacheWarning, match=r"trials\.3\.jsonl: line 2 is incomplete"):
        assert len(TrialCache(cache)) == 5
    parts[0].write_bytes(parts[0].read_bytes()[:-25])
    with pytest.raises(ExperimentError, match=r"trials\.jsonl: line 2 is not a trial record"):
        TrialCache(cache)


def test_corrupt_line_in_the_middle_is_an_error(tmp_path):
    cache = tmp_path / "trials.jsonl"
    run_trials(specs(3, conditions=("normal",)), wall_insertion_trial, cache=cache)
    lines = cache.read_text().splitlines(keepends=True)
    cache.write_text(lines[0] + "garbage\n" + lines[2])
    with pytest.raises(ExperimentError, match=r"line 2 is not a trial record"):
        TrialCache(cache)


def _cli(*args, env=None, **kwargs):
    env = env or dict(os.environ, PYTHONPATH=str(TESTS))
    return subprocess.Popen([sys.executable, "-m", "dlomimic.cli", "experiment", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint,
                            **kwargs)


def test_cli_table2_survives_a_kill_and_resumes(tmp_path):
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"not read by the trial double, only hashed")
    out = tmp_path / "table2"
    args = ["table2", "--demo", str(demo), "--trials", "6", "--out", str(out), "--no-progress",
            "--trial-function", "experiment_trial_double:slow_trial"]
    process = _cli(*args)
    cache = out / "trials.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not cache.exists() or len(cache.read_bytes().splitlines()) < 3):
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    finished = len(TrialCache(cache))
    assert 3 <= finished < 24
    process = _cli(*args[:-1], "experiment_trial_double:wall_insertion_trial")
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    records = [json.loads(line) for line in cache.read_text().splitlines()]
    assert len(records) == 24 and len({r["key"] for r in records}) == 24  # nothing redone, nothing lost
    # The slow and the fast double compute the same outcome: the resumed table equals a fresh one.
    fresh = run_table2(demo, tmp_path / "fresh", trials=6, trial_function=wall_insertion_trial)
    assert (out / "table2.csv").read_text() == (tmp_path / "fresh" / "table2.csv").read_text()
    assert "| replay | 6 |" in stdout and "| normal | 6 |" in stdout
    assert fresh[3].label == "replay"


def test_table2_files_agree_with_the_trials(tmp_path):
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")
    summaries = run_table2(demo, tmp_path, trials=8, workers=1, trial_function=wall_insertion_trial)
    records = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    rows = list(csv.DictReader((tmp_path / "table2.csv").open()))
    assert [r["label"] for r in rows] == ["zero", "normal", "high", "replay"]
    for row, summary in zip(rows, summaries):
        mine = [r["result"] for r in records if r["condition"] == row["label"]]
        c1 = sum(r["constraint_1"] for r in mine)
        assert int(row["constraint_1_successes"]) == c1
        assert float(row["constraint_1_ci_low"]) == pytest.approx(wilson_interval(c1, 8)[0])
        assert float(row["time_mean_s"]) == pytest.approx(np.mean([r["time_s"] for r in mine]))
        assert float(row["peak_force_max_n"]) == pytest.approx(max(r["peak_force_n"] for r in mine))
        assert row["seeds"] == "0 1 2 3 4 5 6 7"
    markdown = (tmp_path / "table2.md").read_text()
    assert "trials_per_condition: 8" in markdown and "| replay | 8 |" in markdown
    assert "| normal vs replay | 8 |" in markdown and "| normal vs zero | 8 |" in markdown
    # The open-loop replay presses far harder than the admittance on this floor.
    assert summaries[3].peak_force_mean_n > 2 * summaries[1].peak_force_mean_n


def assert_rates_plotted(axis, expected: dict[str, list[float]]) -> None:
    """The error-bar curves of `axis` are `expected` ({label: rates}), in that order."""
    curves = errorbars_of(axis)
    assert [label for label, *_ in curves] == list(expected)
    for (label, _, y, _, _), rates in zip(curves, expected.values()):
        np.testing.assert_array_equal(y, rates, err_msg=label)


def test_robustness_and_sweep_write_their_figures(tmp_path, monkeypatch):
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")
    drawn = spy_on_figures(monkeypatch)
    robust = run_robustness(demo, tmp_path / "r", magnitudes=[0.0, 0.015, 0.03], conditions=["normal", "replay"],
                            trials=6, trial_function=wall_insertion_trial)
    assert set(robust) == {(c, m) for c in ("normal", "replay") for m in (0.0, 0.015, 0.03)}
    # The replay baseline's peak force depends on the perturbation magnitude, so results differ per magnitude.
    assert robust[("replay", 0.0)].peak_force_mean_n != robust[("replay", 0.03)].peak_force_mean_n
    (figure,) = drawn["plot_robustness"]
    assert_written(figure, tmp_path / "r" / "robustness.png", dpi=120)
    for axis, name in zip(figure.axes, ("constraint_1", "constraint_2")):
        assert_rates_plotted(axis, {c: [getattr(robust[(c, m)], name).rate for m in (0.0, 0.015, 0.03)]
                                    for c in ("normal", "replay")})
    assert len(list(csv.DictReader((tmp_path / "r" / "robustness.csv").open()))) == 6
    markdown = (tmp_path / "r" / "robustness.md").read_text()
    assert "- direction: radial" in markdown and "| error [mm] | normal: c1, c2 | replay: c1, c2 |" in markdown
    for m in (0.0, 0.015, 0.03):  # one row per magnitude with the counts of the summaries
        cells = [f"{robust[(c, m)].constraint_1.successes}/6, {robust[(c, m)].constraint_2.successes}/6"
                 for c in ("normal", "replay")]
        assert any(line.startswith(f"| {m * 1000:g} | {cells[0]}") and cells[1] in line
                   for line in markdown.splitlines()), (m, cells, markdown)

    names, grids, line = run_sweep(demo, tmp_path / "s1", [("k", [200.0, 400.0, 800.0])], trials=3,
                                   trial_function=wall_insertion_trial)
    assert grids == [[200.0, 400.0, 800.0]] and len(line) == 3
    assert_written(drawn["plot_sweep"][0], tmp_path / "s1" / "sweep.png", dpi=120)
    assert_rates_plotted(drawn["plot_sweep"][0].axes[0], {
        label: [getattr(line[(v,)], name).rate for v in grids[0]]
        for label, name in (("constraint 1", "constraint_1"), ("constraint 2", "constraint_2"), ("both", "success"))})
    _, _, grid = run_sweep(demo, tmp_path / "s2", [("p_k", [0.0, 1000.0]), ("p_tau", [10.0, 40.0])], trials=2,
                           trial_function=wall_insertion_trial)
    assert set(grid) == {(0.0, 10.0), (0.0, 40.0), (1000.0, 10.0), (1000.0, 40.0)}
    heat_map = drawn["plot_sweep"][1]
    assert_written(heat_map, tmp_path / "s2" / "sweep.png", dpi=120)
    np.testing.assert_array_equal(heat_map.axes[0].get_images()[0].get_array(),
                                  [[grid[(r, c)].success.rate for c in (10.0, 40.0)] for r in (0.0, 1000.0)])
    rows = list(csv.DictReader((tmp_path / "s2" / "sweep.csv").open()))
    assert {(float(r["p_k"]), float(r["p_tau"])) for r in rows} == set(grid)
    with pytest.raises(dlomimic.ParameterError, match=r"sweep point \{'k': 10.0, 'k_min': 40.0\}"):
        run_sweep(demo, tmp_path / "s3", [("k", [10.0]), ("k_min", [40.0])], trials=1,
                  trial_function=wall_insertion_trial)


# --- Fig. 7 ---------------------------------------------------------------------------------------

LOG_COLUMNS = ("time", "tau", "e", "e_norm", "m", "d", "k")


def _write_record(path, params, names=None):
    """An execution record in the documented layout from a real HapticPrimitive run."""
    T = 400
    poses = np.tile([0.5, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], (T, 1))
    poses[:, 1] += np.linspace(0.0, 0.02, T)
    poses[:, 2] -= np.linspace(0.0, 0.03, T)
    primitive = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, np.zeros((T, 6)), 0.001), params,
                                         dlomimic.TimeWarp())
    primitive.reset(poses[0])
    actual, desired, wrench = [], [], []
    while not primitive.finished:
        force = np.array([0.0, 0.0, max(0.0, 2000.0 * (0.285 - primitive.pose_d[2])), 0, 0, 0])
        actual.append(primitive.step(force, 0.001))
        desired.append(primitive.pose_d)
        wrench.append(force)
    log = primitive.log
    names = LOG_COLUMNS if names is None else names
    with h5py.File(path, "w") as f:
        g = f.create_group("primitives/0000")
        g.attrs["arm"] = "right"
        n = len(actual)
        g["time"] = np.arange(n) * 0.001
        g["pose"], g["pose_d"] = np.array(actual), np.array(desired)
        g["wrench"], g["wrench_d"] = np.array(wrench), np.zeros((n, 6))
        for name in names:
            g[f"log/{name}"] = log[name]
    return log


ENERGY_COLUMNS = ("storage", "power_port", "power_reference", "power_dissipated", "power_gain",
                  "power_numerical", "tank")


def assert_fig7_column(figure, column: int, signals: dict, log: dict, title: str) -> None:
    """Column `column` of Fig. 7 plots `signals` (time, pose_d, pose, wrench_d, wrench as recorded)
    and the gains of `log`: (a) y, (b) z desired dashed then actual solid, (c) f_y, (d) f_z, (e)
    d and k with m on a twin axis, all against the time since the primitive started."""
    t = signals["time"] - signals["time"][0]
    rows = [("pose", 1, "y [m]"), ("pose", 2, "z [m]"), ("wrench", 1, "f_y [N]"), ("wrench", 2, "f_z [N]")]
    for row, (stream, index, label) in enumerate(rows):
        (axis,) = cell(figure, row, column)
        desired, actual = axis.get_lines()
        assert (desired.get_linestyle(), actual.get_linestyle()) == ("--", "-")
        for line, name in ((desired, f"{stream}_d"), (actual, stream)):
            np.testing.assert_array_equal(line.get_xdata(), t)
            np.testing.assert_array_equal(line.get_ydata(), signals[name][:, index], err_msg=f"{name}[:, {index}]")
        assert axis.get_ylabel() == label
    gains, mass = cell(figure, 4, column)
    assert [line.get_label() for line in gains.get_lines()] == ["d [Ns/m]", "k [N/m]"]
    for line, name in zip(gains.get_lines() + mass.get_lines(), ("d", "k", "m")):
        np.testing.assert_array_equal(line.get_xdata(), log["time"] - signals["time"][0])
        np.testing.assert_array_equal(line.get_ydata(), log[name], err_msg=name)
    assert gains.get_ylabel() == "d, k along e" and mass.get_ylabel() == "m [kg]"
    assert cell(figure, 0, column)[0].get_title() == title


def recorded_signals(path) -> tuple[dict, dict]:
    """The signals and the log of /primitives/0000, read with h5py alone."""
    with h5py.File(path, "r") as f:
        group = f["primitives/0000"]
        signals = {name: group[name][:] for name in ("time", "pose_d", "pose", "wrench_d", "wrench")}
        log = {name: group[f"log/{name}"][:] for name in group["log"]}
    return signals, log


def test_fig7_energy_rows_read_the_energy_columns_and_say_when_they_are_missing(tmp_path):
    tank = dlomimic.AdmittanceParams(p_m=500.0, p_d=2500.0, p_k=5000.0, passivity="tank")
    log = _write_record(tmp_path / "tank.h5", tank, names=LOG_COLUMNS + ENERGY_COLUMNS)
    data = read_primitive_log(tmp_path / "tank.h5")
    for name in ENERGY_COLUMNS:
        np.testing.assert_array_equal(data["log"][name], log[name])
    figure = plot_fig7({"high, tank": tmp_path / "tank.h5"}, tmp_path / "fig7.png", energy=True)
    assert_written(figure, tmp_path / "fig7.png", dpi=110)
    signals, _ = recorded_signals(tmp_path / "tank.h5")
    assert_fig7_column(figure, 0, signals, log, "high, tank: first haptic primitive (right arm)")
    (storage,), (power, dissipated) = cell(figure, 5, 0), cell(figure, 6, 0)
    stored, tank_level, total, _supplied = (line.get_ydata() for line in storage.get_lines())
    np.testing.assert_array_equal(stored, log["storage"])
    np.testing.assert_array_equal(tank_level, log["tank"])
    np.testing.assert_allclose(total, log["storage"] + log["tank"], rtol=0, atol=1e-12)
    assert np.all(np.isfinite(log["tank"]))  # the tank ran: its level is a number
    np.testing.assert_array_equal(power.get_lines()[0].get_ydata(), log["power_gain"])
    np.testing.assert_array_equal(dissipated.get_lines()[0].get_ydata(), log["power_dissipated"])
    assert (storage.get_ylabel(), power.get_ylabel(), dissipated.get_ylabel()) == (
        "energy [J]", "gain power [W]", "dissipated [W]")
    assert cell(figure, 6, 0)[0].get_xlabel() == "time since the primitive started [s]"
    _write_record(tmp_path / "old.h5", dlomimic.AdmittanceParams.paper("normal"))
    with pytest.raises(dlomimic.ParameterError, match=r"the haptic log lacks the energy columns \['storage'"):
        plot_fig7({"normal": tmp_path / "old.h5"}, tmp_path / "fig7.png", energy=True)


def test_fig7_from_recorded_executions(tmp_path):
    log = _write_record(tmp_path / "normal.h5", dlomimic.AdmittanceParams.paper("normal"))
    _write_record(tmp_path / "zero.h5", dlomimic.AdmittanceParams.paper("zero"))
    data = read_primitive_log(tmp_path / "normal.h5")
    assert data["arm"] == "right" and np.array_equal(data["log"]["k"], log["k"])
    figure = plot_fig7({"normal": tmp_path / "normal.h5", "zero": tmp_path / "zero.h5"}, tmp_path / "fig7.png")
    assert_written(figure, tmp_path / "fig7.png", dpi=110)
    assert len(figure.axes) == 2 * (5 + 1)  # five rows per condition, and the twin axis of m
    for column, condition in enumerate(("normal", "zero")):
        signals, recorded_log = recorded_signals(tmp_path / f"{condition}.h5")
        assert_fig7_column(figure, column, signals, recorded_log,
                           f"{condition}: first haptic primitive (right arm)")
    with h5py.File(tmp_path / "normal.h5", "a") as f:  # a second haptic primitive: its title says so
        f.copy("primitives/0000", "primitives/0001")
    second = plot_fig7({"normal": tmp_path / "normal.h5"}, index=1)
    assert cell(second, 0, 0)[0].get_title() == "normal: second haptic primitive (right arm)"
    # The zero condition's gains stay at m, d, k; normal's adapt along the error (eq. (3)).
    zero_gains = [line.get_ydata() for line in cell(figure, 4, 1)[0].get_lines()]
    assert np.all(zero_gains[0] == 600.0) and np.all(zero_gains[1] == 400.0)
    assert np.ptp(cell(figure, 4, 0)[0].get_lines()[1].get_ydata()) > 1.0
    with h5py.File(tmp_path / "empty.h5", "w") as f:
        f.create_group("primitives")
    with pytest.raises(dlomimic.ParameterError, match=r"no group /primitives/0000 \(haptic primitives recorded: none\)"):
        read_primitive_log(tmp_path / "empty.h5")


# --- the command line -----------------------------------------------------------------------------

DOUBLE = "experiment_trial_double:wall_insertion_trial"


def test_cli_sweep_robustness_and_fig6(tmp_path, capsys, monkeypatch):
    from dlomimic import cli
    from synthetic_demo import synthetic_demonstration

    demo = tmp_path / "demo.h5"
    synthetic_demonstration().save(demo)
    drawn = spy_on_figures(monkeypatch)
    assert cli.main(["experiment", "sweep", "--demo", str(demo), "--param", "p_tau", "--values", "x0.5,x1,15",
                     "--trials", "2", "--out", str(tmp_path / "sweep"), "--no-progress",
                     "--trial-function", DOUBLE]) == 0
    assert "p_tau=5 " in capsys.readouterr().out
    assert [r["p_tau"] for r in csv.DictReader((tmp_path / "sweep" / "sweep.csv").open())] == ["5.0", "10.0", "15.0"]
    assert cli.main(["experiment", "robustness", "--demo", str(demo), "--magnitudes", "0,0.02", "--conditions",
                     "normal,replay", "--trials", "2", "--out", str(tmp_path / "rob"), "--no-progress",
                     "--trial-function", DOUBLE]) == 0
    (robustness,) = drawn["plot_robustness"]
    assert_written(robustness, tmp_path / "rob" / "robustness.png", dpi=120)
    rows = list(csv.DictReader((tmp_path / "rob" / "robustness.csv").open()))
    for axis, name in zip(robustness.axes, ("constraint_1", "constraint_2")):  # the figure shows the CSV's rates
        assert_rates_plotted(axis, {c: [float(r[f"{name}_rate"]) for r in rows if r["condition"] == c]
                                    for c in ("normal", "replay")})
    assert cli.main(["experiment", "fig6", "--demo", str(demo), "--out", str(tmp_path / "fig6")]) == 0
    assert "states: I_l I_r, G_l I_r, S_l G_r, I_l M_r" in capsys.readouterr().out
    (fig6,) = drawn["plot_plan"]
    assert_written(fig6, tmp_path / "fig6" / "fig6.png", dpi=100)
    loaded = dlomimic.Demonstration.load(demo)
    np.testing.assert_array_equal(fig6.axes[0].get_lines()[0].get_ydata(), loaded.left.grasp_point)
    np.testing.assert_array_equal(fig6.axes[1].get_lines()[0].get_xdata()[:-1],
                                  [s.start for s in dlomimic.extract_plan(loaded).segments])
    # dlomimic errors: one line naming the command, status 2; --debug raises them.
    assert cli.main(["experiment", "sweep", "--demo", str(demo), "--param", "k", "--param", "d", "--values", "1",
                     "--trial-function", DOUBLE]) == 2
    assert capsys.readouterr().err == ("dlomimic experiment sweep: every --param needs one --values; got 2 --param "
                                       "and 1 --values\n")
    with pytest.raises(dlomimic.ParameterError, match=r"trial function 'nowhere:f' cannot be imported"):
        cli.main(["experiment", "table2", "--demo", str(demo), "--trial-function", "nowhere:f", "--debug"])


def test_fig7_rebuilds_desired_and_actual_from_a_log_only_record(tmp_path):
    from synthetic_demo import synthetic_demonstration

    demo = synthetic_demonstration()
    plan = dlomimic.extract_plan(demo)
    first = min((step.start, arm, step) for arm in ("left", "right") for step in getattr(plan, arm)
                if step.primitive == "M")
    arm, reference = first[1], first[2].reference
    primitive = dlomimic.HapticPrimitive(reference, dlomimic.AdmittanceParams.paper("normal"), dlomimic.TimeWarp())
    primitive.reset(reference.poses[0])
    n, dt, t0 = 300, 0.001, 50.0
    poses = np.array([primitive.step(np.array([0.0, 0.0, 1.0, 0, 0, 0]), dt) for _ in range(n)])
    log = primitive.log
    with h5py.File(tmp_path / "exec.h5", "w") as f:
        f["t"] = t0 + np.arange(n) * dt
        f[f"{arm}/pose"] = poses
        f[f"{arm}/wrench"] = np.tile([0.0, 0.0, 1.0, 0, 0, 0], (n, 1))
        g = f.create_group("primitives/0000")
        g.attrs["arm"] = arm
        for name in ("tau", "e", "e_norm", "m", "d", "k"):
            g[name] = log[name]
        g["time"] = t0 + log["time"] - log["time"][0]
    with pytest.raises(dlomimic.ParameterError, match=r"stores only the log; pass the demonstration"):
        read_primitive_log(tmp_path / "exec.h5")
    data = read_primitive_log(tmp_path / "exec.h5", 0, demo)
    assert data["arm"] == arm and data["pose_d"].shape == (len(log["tau"]), 7)
    # tau = 0 on the first step: the desired pose is the chunk's first sample; tau is fractional later:
    # between the two neighbouring samples of the reference (linear interpolation of positions).
    np.testing.assert_allclose(data["pose_d"][0], reference.poses[0], atol=1e-12)
    k = len(log["tau"]) // 2
    lo, hi = int(np.floor(log["tau"][k])), int(np.ceil(log["tau"][k]))
    w = log["tau"][k] - lo
    np.testing.assert_allclose(data["pose_d"][k, :3], (1 - w) * reference.poses[lo, :3] + w * reference.poses[hi, :3],
                               atol=1e-9)
    np.testing.assert_allclose(data["pose"], poses[: len(log["tau"])], atol=1e-9)  # log time = recorded t
    figure = plot_fig7({"normal": tmp_path / "exec.h5"}, tmp_path / "fig7.png", demo=demo)
    assert_written(figure, tmp_path / "fig7.png", dpi=110)
    assert_fig7_column(figure, 0, data, log | {"time": t0 + log["time"] - log["time"][0]},
                       f"normal: first haptic primitive ({arm} arm)")
    np.testing.assert_allclose(cell(figure, 0, 0)[0].get_lines()[1].get_ydata(), poses[: len(log["tau"]), 1],
                               atol=1e-9)  # the actual y is the recorded arm stream


def test_mcnemar_exact_matches_the_binomial_test():
    from dlomimic.experiments.stats import mcnemar_exact

    a = [True] * 7 + [False] * 2 + [True] * 5 + [False] * 6
    b = [False] * 7 + [True] * 2 + [True] * 5 + [False] * 6
    n_ab, n_ba, p = mcnemar_exact(a, b)
    assert (n_ab, n_ba) == (7, 2)
    assert p == pytest.approx(scipy.stats.binomtest(2, 9, 0.5).pvalue, abs=1e-12)
    assert mcnemar_exact([True, False], [True, False]) == (0, 0, 1.0)
    assert mcnemar_exact([True] * 3, [False] * 3)[2] == pytest.approx(0.25)  # 2 * (1/2)^3
    with pytest.raises(dlomimic.ParameterError, match=r"equal lengths; got 2 and 1"):
        mcnemar_exact([True, False], [True])


def _enumerated_p(d):
    """Two-sided exact p by enumerating all sign flips of the non-zero differences, Pratt ranks."""
    d = [round(v, 9) for v in d]
    ranks = scipy.stats.rankdata(np.abs(d))
    nonzero = [r for r, v in zip(ranks, d) if v != 0]
    observed = sum(r for r, v in zip(ranks, d) if v > 0)
    sums = [sum(r for r, s in zip(nonzero, signs) if s) for signs in itertools.product((0, 1), repeat=len(nonzero))]
    below = sum(1 for s in sums if s <= observed + 1e-9) / len(sums)
    above = sum(1 for s in sums if s >= observed - 1e-9) / len(sums)
    return min(1.0, 2 * min(below, above))

def test_wilcoxon_without_ties_or_zeros_equals_scipys_exact_test():
    rng = np.random.default_rng(4)
    for n in (5, 9, 14):
        x = rng.normal(size=n)
        y = x + rng.normal(0.3, 1.0, size=n)
        ours = wilcoxon_signed_rank(x, y)
        theirs = scipy.stats.wilcoxon(x, y, method="exact")
        assert ours.method == "exact" and ours.zeros == 0
        assert ours.statistic == theirs.statistic
        assert ours.p_value == pytest.approx(theirs.pvalue, rel=1e-12)

def test_wilcoxon_with_ties_and_zeros_is_exact_by_enumeration_and_its_normal_p_is_scipys():
    # Tolerances in mm on a 5 mm grid: many ties, several zero differences.
    x = [40, 45, 35, 40, 60, 25, 40, 55, 50, 45, 30, 40]
    y = [40, 35, 35, 30, 45, 30, 40, 40, 40, 35, 30, 35]
    ours = wilcoxon_signed_rank(x, y)
    d = np.subtract(x, y)
    assert (ours.pairs, ours.zeros, ours.positive, ours.negative) == (12, 4, 7, 1)
    ranks = scipy.stats.rankdata(np.abs(d))
    assert ours.r_plus == ranks[d > 0].sum() and ours.r_minus == ranks[d < 0].sum()
    assert ours.p_value == pytest.approx(_enumerated_p(d), rel=1e-12)
    approx = scipy.stats.wilcoxon(x, y, zero_method="pratt", method="approx")
    assert ours.statistic == approx.statistic and ours.p_normal == pytest.approx(approx.pvalue, rel=1e-12)
    assert ours.median_difference == np.median(d)
    # Floating-point grid values tie as decimals do (0.045 - 0.04 and 0.04 - 0.035).
    metres = wilcoxon_signed_rank([0.045, 0.04, 0.05], [0.04, 0.035, 0.045])
    assert (metres.r_plus, metres.positive) == (6.0, 3)
    # All equal: no evidence either way.
    assert wilcoxon_signed_rank([1, 2], [1, 2]).p_value == 1.0
    with pytest.raises(dlomimic.ParameterError, match=r"equal lengths; got 2 and 1"):
        wilcoxon_signed_rank([1, 2], [1])

def test_quartiles_are_numpys_linear_percentiles():
    for values in ([0.04], [0.04, 0.03], [-0.005, 0.0, 0.035, 0.04, 0.06, 0.08, 0.08]):
        assert quartiles(values) == pytest.approx(tuple(np.percentile(values, [25, 50, 75])), abs=1e-15)


def test_robustness_reports_mcnemar_against_normal_per_magnitude(tmp_path):
    from experiment_trial_double import threshold_trial

    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")
    magnitudes = [0.0, 0.03, 0.06]
    run_robustness(demo, tmp_path / "r", magnitudes=magnitudes, conditions=["normal", "high", "replay"], trials=8,
                   direction="x+", trial_function=threshold_trial)
    text = (tmp_path / "r" / "robustness.md").read_text()
    assert "| error [mm] | comparison | pairs |" in text
    for m in magnitudes:
        normal = [threshold_trial(TrialSpec("d", "normal", s, options=TrialOptions(perturbation=PerturbationModel(base_error=m, direction="x+"))))["success"]
                  for s in range(8)]
        for other in ("high", "replay"):
            mine = [threshold_trial(TrialSpec("d", other, s, options=TrialOptions(perturbation=PerturbationModel(base_error=m, direction="x+"))))["success"]
                    for s in range(8)]
            n_ab, n_ba, p = mcnemar_exact(normal, mine)
            (row,) = [line for line in text.splitlines() if line.startswith(f"| {m * 1000:g} | normal vs {other} | 8 |")]
            assert row.endswith(f"| {n_ab} / {n_ba}, p = {p:.3g} |"), row  # the last column: both constraints


def test_two_runs_cannot_share_a_cache(tmp_path):
    cache = TrialCache(tmp_path / "trials.jsonl")
    with cache.exclusive():
        with pytest.raises(ExperimentError, match=r"trials.jsonl is in use by another run \(locked\)"):
            run_trials(specs(1), wall_insertion_trial, cache=tmp_path / "trials.jsonl")
    assert len(run_trials(specs(1), wall_insertion_trial, cache=tmp_path / "trials.jsonl")) == 4


def test_execution_results_are_normalized_for_the_statistics():
    from dlomimic.experiments.trials import normalize_result

    spec = TrialSpec(demo="d", condition="replay", seed=4)
    raw = {"condition": "normal", "seed": 4, "constraint_1": True, "constraint_2": False, "time_s": 80.0,
           "perturbation": {"dx": 0.0}, "peak_force": 12.5, "reason": "done", "message": "plan done"}
    out = normalize_result(raw, spec)
    assert out["condition"] == "replay" and out["success"] is False
    assert (out["peak_force_n"], out["status"], out["message"]) == (12.5, "done", "plan done")
    assert summarize("replay", [out]).peak_force_max_n == 12.5


def _events_trial(spec):
    """A stand-in trial whose constraint events depend on the seed: c1 in state 3 at 20 + seed s,
    c2 in state 8 at 60 s for even seeds only, c1 lost again at 70 s for seed 1."""
    events = [{"t": 20.0 + spec.seed, "step": 3, "constraint_1": True, "constraint_2": False}]
    if spec.seed % 2 == 0:
        events.append({"t": 60.0, "step": 8, "constraint_1": True, "constraint_2": True})
    if spec.seed == 1:
        events.append({"t": 70.0, "step": 8, "constraint_1": False, "constraint_2": False})
    last = events[-1]
    return {"constraint_1": last["constraint_1"], "constraint_2": last["constraint_2"], "time_s": 80.0,
            "peak_force": 10.0, "reason": "done", "constraint_events": events}


def test_table2_reports_each_insertion_on_its_own(tmp_path):
    from dlomimic.experiments.trials import normalize_result

    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")

    def trial(spec):
        return normalize_result(_events_trial(spec), spec)

    summaries = run_table2(demo, tmp_path, trials=4, workers=1, conditions=("normal",), trial_function=trial)
    # Seeds 0..3: c1 first at 20, 21, 22, 23 s, lost in seed 1; c2 at 60 s in seeds 0 and 2.
    c1, c2 = summaries[0].insertions
    assert (c1.trials, c1.inserted, c1.lost) == (4, 4, 1)
    assert c1.first_time_mean_s == pytest.approx(21.5) and c1.first_time_std_s == pytest.approx(np.std([20, 21, 22, 23], ddof=1))
    assert (c2.trials, c2.inserted, c2.lost, c2.first_time_mean_s) == (4, 2, 0, pytest.approx(60.0))
    assert summaries[0].constraint_1.successes == 3  # the final configuration: seed 1 lost it
    records = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    one = next(r["result"] for r in records if r["seed"] == 1)
    assert (one["constraint_1_time_s"], one["constraint_1_step"], one["constraint_1_lost"]) == (21.0, 3, True)
    assert one["constraint_2_time_s"] is None
    row = next(csv.DictReader((tmp_path / "table2.csv").open()))
    assert (row["constraint_1_inserted"], row["constraint_1_lost"], row["constraint_2_inserted"]) == ("4", "1", "2")
    assert float(row["constraint_2_first_time_mean_s"]) == pytest.approx(60.0)
    markdown = (tmp_path / "table2.md").read_text()
    assert "| normal | 4/4 | 21.5 ± 1.3 | 1/4 | 2/4 | 60.0 ± 0.0 | 0/2 |" in markdown
    # Results cached before the fields existed are summarised from their events.
    old = [{k: v for k, v in r["result"].items() if not k.startswith(("constraint_1_", "constraint_2_"))}
           | {"seed": r["seed"]} for r in records]
    assert summarize("normal", old).insertions == summaries[0].insertions


def thread_environment(spec):
    """A 'trial' that reports the thread caps its worker process sees."""
    return {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "LP_NUM_THREADS")}


def test_worker_processes_run_one_thread_per_library(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setenv("LP_NUM_THREADS", "3")  # a user's own setting wins
    (record, _) = run_trials(specs(2, conditions=("normal",)), thread_environment, workers=2)
    assert record["result"] == {"OMP_NUM_THREADS": "1", "LP_NUM_THREADS": "3"}
    assert "OMP_NUM_THREADS" not in os.environ  # the parent's environment is restored


def test_perception_is_part_of_the_key_only_when_given():
    plain = TrialSpec(demo="d", condition="normal", seed=0, demo_sha256=SHA)
    oracle = TrialSpec(demo="d", condition="normal", seed=0, demo_sha256=SHA, options=TrialOptions(run=RunOptions(perception="oracle")))
    assert "perception" not in plain.key and '"perception":"oracle"' in oracle.key
    with pytest.raises(dlomimic.ParameterError, match=r"^RunOptions.perception must be 'vision' or 'oracle'; got 'eyes'$"):
        TrialSpec(demo="d", condition="normal", seed=0, options=TrialOptions(run=RunOptions(perception="eyes")))
    assert {s.run_options().perception for s in paired_specs("d", ["zero"], 2, demo_sha256=SHA, options=TrialOptions(run=RunOptions(perception="oracle")))} == {"oracle"}


# --- Ctrl-C and the bound on --workers (the command as a user runs it) ----------------------------

def _interrupt_table2(tmp_path, workers: int, whole_group: bool, sig=signal.SIGINT):
    """`experiment table2` on the stalling double (8 trials finish at once, the rest take 60 s
    each), interrupted once the 8 are stored. Returns (process, stderr, seconds from SIGINT to
    exit, the cache, the args)."""
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"hashed only")
    out = tmp_path / "table2"
    args = ["table2", "--demo", str(demo), "--trials", "6", "--out", str(out), "--no-progress",
            "--workers", str(workers), "--trial-function", "experiment_trial_double:stalling_trial"]
    process = _cli(*args, start_new_session=True)
    cache = out / "trials.jsonl"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and (not cache.exists() or len(cache.read_bytes().splitlines()) < 8):
        time.sleep(0.05)
    time.sleep(0.5)  # the workers are inside the 60 s trials now
    sent = time.monotonic()
    if whole_group:  # what a terminal's Ctrl-C does: SIGINT to every process of the group
        os.killpg(process.pid, sig)
    else:
        process.send_signal(sig)
    _, stderr = process.communicate(timeout=60)
    return process, stderr, time.monotonic() - sent, cache, args


def _group_is_gone(pgid: int) -> bool:
    for _ in range(50):
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("workers, whole_group", [(1, True), (2, True), (2, False)])
def test_ctrl_c_keeps_finished_trials_and_exits_promptly(tmp_path, workers, whole_group):
    process, stderr, seconds, cache, args = _interrupt_table2(tmp_path, workers, whole_group)
    assert process.returncode == 130, stderr
    assert seconds < 10, seconds
    assert stderr.splitlines() == ["dlomimic experiment table2: interrupted after 8 of 24 trials; "
                                   "re-run the same command to resume"], stderr
    assert _group_is_gone(process.pid), "a worker process outlived the command"
    kept = cache.read_text().splitlines()
    assert len(kept) == 8 and {json.loads(line)["seed"] for line in kept} == {0, 1}
    print(f"\nCtrl-C of table2 --workers {workers} ({'process group' if whole_group else 'main process'}): "
          f"exit after {seconds:.2f} s")
    # The same command resumes: the 8 stored trials are not run again.
    process = _cli(*args[:-1], "experiment_trial_double:wall_insertion_trial")
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    lines = cache.read_text().splitlines()
    assert lines[:8] == kept and len(lines) == 24


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs 2 cores")
def test_sigterm_stops_the_workers_and_keeps_finished_trials(tmp_path):
    """`kill PID` of the command alone (not its group): the workers must not outlive it, computing
    trials nobody stores."""
    process, stderr, seconds, cache, _ = _interrupt_table2(tmp_path, 2, whole_group=False, sig=signal.SIGTERM)
    assert process.returncode == 130, stderr
    assert seconds < 10, seconds
    assert _group_is_gone(process.pid), "a worker process outlived the command"
    assert len(cache.read_text().splitlines()) == 8


def test_workers_beyond_the_cores_are_refused(tmp_path):
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"hashed only")
    cores = len(os.sched_getaffinity(0))
    process = _cli("table2", "--demo", str(demo), "--trials", "1", "--out", str(tmp_path / "t"),
                   "--workers", "1000", "--trial-function", "experiment_trial_double:wall_insertion_trial")
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 2
    assert stderr.splitlines() == [f"dlomimic experiment table2: workers = 1000 is more than the {cores} cores "
                                   f"of this machine; use at most --workers {cores} (each worker keeps one core busy)"]
    assert not (tmp_path / "t" / "trials.jsonl").exists()


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="needs 2 cores")
def test_workers_beyond_the_memory_are_reduced_with_a_warning(tmp_path):
    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"hashed only")
    process = _cli("table2", "--demo", str(demo), "--trials", "1", "--out", str(tmp_path / "t"), "--no-progress",
                   "--workers", "2", "--trial-function", "experiment_trial_double:wall_insertion_trial",
                   env=dict(os.environ, PYTHONPATH=str(TESTS), DLOMIMIC_WORKER_MEMORY_MB="1e12"))
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    warning, = [line for line in stderr.splitlines() if "warning" in line]
    assert re.fullmatch(r"dlomimic experiment table2: warning: starting 1 workers instead of 2: \d+ MB of memory "
                        r"is available and a worker needs about 1000000000000 MB", warning), warning
    assert len((tmp_path / "t" / "trials.jsonl").read_text().splitlines()) == 4


def test_check_workers_against_cores_and_memory(monkeypatch):
    from dlomimic.experiments import WorkersReducedWarning, check_workers, executors

    monkeypatch.setattr(executors, "_cores", lambda: 8)
    monkeypatch.setattr(executors, "_available_memory_mb", lambda: 2000.0)  # 4 workers of 450 MB fit
    assert check_workers(1) == 1 and check_workers(4) == 4
    with pytest.warns(WorkersReducedWarning, match="starting 4 workers instead of 6: 2000 MB"):
        assert check_workers(6) == 4
    with pytest.raises(dlomimic.ParameterError, match="workers = 9 is more than the 8 cores"):
        check_workers(9)
    monkeypatch.setenv("DLOMIMIC_WORKER_MEMORY_MB", "-5")
    with pytest.raises(dlomimic.ParameterError, match="DLOMIMIC_WORKER_MEMORY_MB must be a number of megabytes > 0"):
        check_workers(2)


def test_ctrl_c_on_dask_keeps_finished_trials_and_exits_promptly(tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", str(TESTS))  # the workers import the trial double by name
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        demo = tmp_path / "demo.h5"
        _fake_demo(demo, b"hashed only")
        out = tmp_path / "table2"
        process = _cli("table2", "--demo", str(demo), "--trials", "6", "--out", str(out), "--no-progress",
                       "--scheduler", cluster.scheduler_address,
                       "--trial-function", "experiment_trial_double:stalling_trial")
        cache = out / "trials.jsonl"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (not cache.exists() or len(cache.read_bytes().splitlines()) < 8):
            time.sleep(0.05)
        time.sleep(0.5)
        sent = time.monotonic()
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
        seconds = time.monotonic() - sent
    assert process.returncode == 130, stderr
    assert seconds < 10, seconds
    # (distributed may log its own lines about the cancelled tasks before ours)
    assert "Traceback" not in stderr, stderr
    assert stderr.splitlines()[-1] == ("dlomimic experiment table2: interrupted after 8 of 24 trials; "
                                       "re-run the same command to resume"), stderr
    assert len(cache.read_text().splitlines()) == 8
    print(f"\nCtrl-C of table2 on Dask: exit after {seconds:.2f} s")


def test_trial_records_have_short_reprs(tmp_path):
    table = specs(1, conditions=("normal",))
    record, = run_trials(table, wall_insertion_trial, cache=tmp_path / "trials.jsonl")
    text = repr(record)
    assert re.fullmatch(r"TrialRecord\(normal seed 0: constraint 1 (yes|no), constraint 2 (yes|no), \d+\.\d s, "
                        r"peak force \d+\.\d N, (finished|timeout); wall \d+\.\d s\)", text), text
    assert record.to_dict() == json.loads(json.dumps(record)) and type(record.to_dict()) is dict
    assert repr(table[0]) == "TrialSpec(normal, seed 0, demo.h5)"
    assert repr(TrialSpec(demo="d.h5", condition="zero", seed=3, options=TrialOptions(perturbation=PerturbationModel(base_error=0.04, direction="x"), control=ControlOptions(params={"k": 200.0})))) == "TrialSpec(zero, seed 3, d.h5, k=200, base_error 0.04 m, error_direction x)"


def test_robustness_figure_redraws_from_its_csv(tmp_path, capsys, monkeypatch):
    from dlomimic import cli
    from dlomimic.experiments.robustness import read_robustness_csv

    demo = tmp_path / "demo.h5"
    _fake_demo(demo, b"demo")
    summaries = run_robustness(demo, tmp_path / "rob", magnitudes=[0.0, 0.02], conditions=("normal", "replay"),
                               trials=3, trial_function=wall_insertion_trial)
    assert read_robustness_csv(tmp_path / "rob" / "robustness.csv") == summaries
    committed = TESTS.parents[1] / "docs" / "results" / "robustness_x.csv"
    png = tmp_path / "redrawn.png"
    drawn = spy_on_figures(monkeypatch)
    assert cli.main(["experiment", "robustness-plot", str(committed), "--direction", "x", "--out", str(png)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {png}"
    assert len(read_robustness_csv(committed)) == 24  # 4 conditions x 6 magnitudes
    (figure,) = drawn["plot_robustness"]
    assert_written(figure, png, dpi=120)
    rows = list(csv.DictReader(committed.open()))
    conditions = list(dict.fromkeys(r["condition"] for r in rows))
    assert conditions == ["zero", "normal", "high", "replay"]
    for axis, name in zip(figure.axes, ("constraint_1", "constraint_2")):  # the committed rates and intervals
        curves = errorbars_of(axis)
        assert [label for label, *_ in curves] == conditions
        for (label, _, y, low, high), condition in zip(curves, conditions):
            mine = sorted((r for r in rows if r["condition"] == condition), key=lambda r: float(r["base_error_m"]))
            np.testing.assert_allclose(y, [float(r[f"{name}_rate"]) for r in mine], rtol=1e-15)
            np.testing.assert_allclose(low, [float(r[f"{name}_ci_low"]) for r in mine], rtol=1e-12)
            np.testing.assert_allclose(high, [float(r[f"{name}_ci_high"]) for r in mine], rtol=1e-12)
        assert axis.get_xlabel() == "base position error across the constraint walls (x) [mm]"


def test_passivity_is_part_of_the_key_and_reaches_execute(monkeypatch):
    from dlomimic.execution import simulated as execution
    from dlomimic.experiments import trials

    assert trials.PASSIVITY_MODES == execution.PASSIVITY_MODES
    plain = TrialSpec(demo="a.h5", condition="high", seed=3, demo_sha256=SHA)
    off = TrialSpec(demo="a.h5", condition="high", seed=3, demo_sha256=SHA, options=TrialOptions(control=ControlOptions(passivity="off")))
    tank = TrialSpec(demo="a.h5", condition="high", seed=3, demo_sha256=SHA, options=TrialOptions(control=ControlOptions(passivity="tank")))
    # "off" computes what runs before the option did, so it shares their key (their cache stays valid)
    assert off.key == plain.key and off.control_options().passivity is None and "passivity" not in plain.key
    assert tank.key != plain.key and '"passivity":"tank"' in tank.key
    with pytest.raises(dlomimic.ParameterError, match=r"passivity must be one of off, tank or None; got 'on'"):
        TrialSpec(demo="d", condition="zero", seed=0, options=TrialOptions(control=ControlOptions(passivity="on")))
    calls = []

    class Result:
        reason = dlomimic.RunReason.done

        def to_dict(self):
            return {"constraint_1": True, "constraint_2": True, "time_s": 1.0, "peak_force": 2.0, "reason": "done"}

    def fake_execute(demo, condition, seed, **options):
        calls.append(options)
        return Result()

    monkeypatch.setattr(execution, "execute", fake_execute)
    trials.run_execution_trial(tank)
    assert calls[-1]["control"].passivity == "tank"
    trials.run_execution_trial(plain)
    assert calls[-1]["control"].passivity is None
    # with overrides the rebuilt params carry the mode too
    swept = TrialSpec(demo="a.h5", condition="high", seed=3, options=TrialOptions(control=ControlOptions(params={"p_m": 2500.0}, passivity="tank")))
    assert trials.admittance_params(swept).passivity == "tank"


def test_the_admittance_field_lists_are_the_bindings():
    """The sweepable fields (trial keys, CLI help) are the law's scalars in the binding's order;
    Table I's are those without the floors, the keywords whose default the constructor derives."""
    from dlomimic.execution import options as options

    fields = dlomimic.AdmittanceParams.fields()
    assert options.ADMITTANCE_LAW_FIELDS == fields[:fields.index("passivity")]
    assert options.ADMITTANCE_FIELDS == ("m", "d", "k", "p_m", "p_d", "p_k", "k_min", "d_min")
    assert options.TABLE1_FIELDS == ("m", "d", "k", "p_m", "p_d", "p_k")
    signature = dlomimic.AdmittanceParams.__init__.__doc__.splitlines()[0]
    derived = tuple(re.findall(r"(\w+): Optional\[float\] = None", signature))
    assert derived == ("k_min", "d_min")
    assert options.TABLE1_FIELDS == tuple(n for n in options.ADMITTANCE_FIELDS if n not in derived)


def test_with_passivity_keeps_every_other_field():
    from dlomimic.execution.simulated import with_passivity

    base = dlomimic.AdmittanceParams(p_m=50.0, k=300.0, d_min=250.0, K_o=[40.0, 30.0, 20.0], form="tracking")
    tank = with_passivity(base, "tank")
    assert tank.passivity == "tank" and with_passivity(base, None) is base
    assert repr(tank) == repr(base).replace("passivity='off')", "passivity='tank', tank_initial=0.5, "
                                            "tank_max=1, tank_min=0.01, tank_share=1)")


def _tiny_h5(path, created: str, t0: float = 0.0) -> None:
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["created"] = created
        f.attrs["scene"] = '{"tube_segments": 25}'
        f.create_dataset("t", data=np.arange(5) * 1e-3 + t0)
        f.create_group("left").create_dataset("pose", data=np.ones((5, 7)))


def test_demo_digest_is_the_content_not_the_timestamp(tmp_path):
    """The same data written at another time has another file SHA but the same digest (a fresh
    machine continues from committed lines), as has a file with more ground truth; one changed
    sample or a changed scene changes the digest."""
    from dlomimic.experiments.trials import demo_digest, file_sha256

    a, b, c = tmp_path / "a.h5", tmp_path / "b.h5", tmp_path / "c.h5"
    _tiny_h5(a, "2026-12-14T00:00:00")
    _tiny_h5(b, "2031-01-01T12:00:00")
    _tiny_h5(c, "2026-12-14T00:00:00", t0=1e-9)
    assert file_sha256(a) != file_sha256(b)
    assert demo_digest(a) == demo_digest(b)
    assert demo_digest(c) != demo_digest(a)
    import h5py

    with h5py.File(b, "r+") as f:  # what an execution never reads: the ground truth, the render state
        f.create_group("sim_state").create_dataset("qpos", data=np.zeros((3, 4)))
        f.attrs["schema_version"] = 2
    assert demo_digest(b) == demo_digest(a)
    with h5py.File(b, "r+") as f:  # what it reads: the scene
        f.attrs["scene"] = '{"tube_segments": 20}'
    assert demo_digest(b) != demo_digest(a)
    with pytest.raises(ParameterError, match="cannot read the demonstration"):
        demo_digest(tmp_path / "missing.h5")


def test_rekey_tool_moves_file_sha_lines_to_the_content_digest(tmp_path):
    """tools/rekey_trials.py: a line keyed by the demo's file SHA (before 2026-12-15) is found by
    today's spec of the same trial after re-keying; a line of another demo is left alone."""
    import subprocess
    import sys

    from conftest import REPO_ROOT
    from dlomimic.experiments.cache import TrialCache, record_line
    from dlomimic.experiments.trials import demo_digest, file_sha256

    demo = tmp_path / "demo.h5"
    _tiny_h5(demo, "2026-12-14T00:00:00")
    old = TrialSpec(demo=str(demo), condition="normal", seed=2, demo_sha256=file_sha256(demo))
    other = TrialSpec(demo=str(demo), condition="normal", seed=3, demo_sha256="f" * 64)
    cache = tmp_path / "trials.jsonl"
    cache.write_bytes(record_line(old, {"success": True}, 1.0) + record_line(other, {"success": False}, 1.0))
    run = subprocess.run([sys.executable, str(REPO_ROOT / "tools" / "rekey_trials.py"), str(demo), str(cache)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "1 of 2 lines re-keyed" in run.stdout
    today = paired_specs(demo, ["normal"], 3)[2]
    records = TrialCache(cache).records
    assert today.demo_sha256 == demo_digest(demo)
    assert records[today.key]["result"] == {"success": True}
    assert other.key in records


def test_trial_lines_from_before_the_force_figures_load_and_show_them_as_unknown():
    """docs/results/ holds trial lines recorded before issue 15's force fields: they still load,
    summarise and tabulate, the new figures as NaN / "-"."""
    from dlomimic.experiments.stats import summarize
    from dlomimic.experiments.table2 import format_table2

    cache = TrialCache(TESTS.parents[1] / "docs" / "results" / "table2_trials.jsonl")
    records = [cache.get(key) for key in list(cache.records)]
    assert records and all("peak_force_by_kind" not in r["result"] for r in records)
    normal = [r["result"] | {"seed": r["seed"]} for r in records if r["condition"] == "normal"]
    summary = summarize("normal", normal)
    assert all(math.isnan(v) for v in summary.peak_force_by_kind_max_n.values())
    assert math.isnan(summary.internal_force_max_n) and summary.safety_stops == {}
    assert summary.peak_force_max_n == max(r["peak_force_n"] for r in normal)  # the old figure stays
    assert f"| {summary.peak_force_mean_n:.1f} / {summary.peak_force_max_n:.1f} | - / - / - / - | - |" in format_table2([summary])


def test_fig7_rebuilds_the_registered_reference_from_the_recorded_offset(tmp_path):
    """A registered execution records its reference offset (/primitives/<i> attr reference_offset):
    the log-only rebuild then gives exactly the pose_d the primitive tracked."""
    from synthetic_demo import synthetic_demonstration

    demo = synthetic_demonstration()
    plan = dlomimic.extract_plan(demo)
    arm, step = min(((arm, step) for arm in ("left", "right") for step in getattr(plan, arm)
                     if step.primitive == "M"), key=lambda item: item[1].start)
    offset = np.array([0.03, -0.01, 0.0])
    primitive = dlomimic.HapticPrimitive(step.reference, dlomimic.AdmittanceParams.paper("normal"), dlomimic.TimeWarp())
    primitive.reference_offset = offset
    primitive.reset(step.reference.poses[0] + np.r_[offset, 0, 0, 0, 0])
    n, dt, t0 = 200, 0.001, 10.0
    poses, desired = [], []
    for _ in range(n):
        poses.append(primitive.step(np.zeros(6), dt))
        desired.append(primitive.pose_d)
    log = primitive.log
    with h5py.File(tmp_path / "exec.h5", "w") as f:
        f["t"] = t0 + np.arange(n) * dt
        f[f"{arm}/pose"] = np.array(poses)
        f[f"{arm}/wrench"] = np.zeros((n, 6))
        g = f.create_group("primitives/0000")
        g.attrs["arm"] = arm
        g.attrs["reference_offset"] = offset
        for name in ("tau", "e", "e_norm", "m", "d", "k"):
            g[name] = log[name]
        g["time"] = t0 + log["time"] - log["time"][0]
    data = read_primitive_log(tmp_path / "exec.h5", 0, demo)
    # The log's tau is after each step, pose_d the sample before it: compare from the second step on.
    np.testing.assert_allclose(data["pose_d"][:-1, :3], np.array(desired)[1:, :3], atol=1e-12)
    with pytest.raises(dlomimic.InvalidSample, match=r"reference_offset"):
        primitive.reference_offset = [np.nan, 0.0, 0.0]
