"""The Optuna gain tuning (`dlomimic.experiments.tune`) on a synthetic trial function whose outcome
is known: each complete trial's value is the objective recomputed from its units, the whole study
stays within its execution budget (counted in the trial lines), a second call continues the
SQLite study without executing a finished unit again, and the held-out judgement's McNemar tests
are those of the outcomes."""
from __future__ import annotations

import json

import pytest

import dlomimic
from dlomimic.experiments.cache import TrialCache
from dlomimic.experiments.stats import mcnemar_exact
from dlomimic.experiments.trials import TrialSpec
from dlomimic.experiments.tune import DIRECTIONS, HELDOUT_SEEDS, TRAINING_SEEDS, judge_heldout, run_tuning, unit_specs



def inserts(spec) -> bool:
    """Large p_tau helps; one seed in three inserts anyway; the replay only on even seeds."""
    if spec.condition == "replay":
        return spec.seed % 2 == 0
    return (spec.options.control.warp() or dlomimic.TimeWarp()).p_tau >= 15.0 or spec.seed % 3 == 0


def peak(spec: TrialSpec) -> float:
    return 40.0 + 5.0 * spec.seed + (10.0 if spec.options.perturbation.direction == "x+" else 0.0)


def synthetic_trial(spec: TrialSpec) -> dict:
    ok = inserts(spec)
    return {"constraint_1": True, "constraint_2": ok, "success": ok, "time_s": 90.0, "peak_force_n": peak(spec),
            "status": "done", "reason": "done"}


def refuse(spec: TrialSpec) -> dict:
    raise AssertionError(f"executed {spec!r} again")


def test_values_budget_and_resume(demo_path, tmp_path):
    study = run_tuning(demo_path, tmp_path, budget=6, max_executions=70, trial_function=synthetic_trial)
    lines = TrialCache(tmp_path / "trials.jsonl").records
    assert 0 < len(lines) <= 70
    specs = {record["key"]: TrialSpec.from_dict(dict(json.loads(record["key"]), demo="any.h5"))
             for record in lines.values()}
    assert {(s.options.perturbation.base_error, s.options.perturbation.direction, s.options.control.register_references)
            for s in specs.values()} == {(0.03, d, True) for d in DIRECTIONS}
    assert {s.seed for s in specs.values()} <= set(TRAINING_SEEDS)
    data = json.loads((tmp_path / "study.json").read_text())
    complete = [t for t in data["trials"] if t["state"] == "COMPLETE"]
    assert complete and data["best_trial"] == max(complete, key=lambda t: t["value"])["number"]
    assert sum(t["executions"] for t in data["trials"]) == len(lines)
    for trial in complete:
        units = unit_specs("any.h5", "", TRAINING_SEEDS, overrides=trial["overrides"])
        assert len(units) == 20
        expected = sum(map(inserts, units)) / len(units) - 0.1 * sum(map(peak, units)) / len(units) / 100.0
        assert trial["value"] == pytest.approx(expected, abs=1e-12)
        assert trial["successes"] == sum(map(inserts, units))
    # A second call continues the same study: new trials only, no finished unit executed again.
    before = len(data["trials"])
    again = run_tuning(demo_path, tmp_path, budget=2, max_executions=70,
                       trial_function=lambda spec: synthetic_trial(spec) if spec.key not in lines else refuse(spec))
    assert before <= len(again.trials) <= before + 2
    assert len(TrialCache(tmp_path / "trials.jsonl").records) <= 70


def test_the_execution_budget_stops_the_search(demo_path, tmp_path):
    run_tuning(demo_path, tmp_path, budget=10, max_executions=9, trial_function=synthetic_trial)
    assert len(TrialCache(tmp_path / "trials.jsonl").records) <= 9
    data = json.loads((tmp_path / "study.json").read_text())
    assert data["trials"][-1]["state"] == "PRUNED"


def test_heldout_judgement(demo_path, tmp_path):
    run_tuning(demo_path, tmp_path, budget=3, max_executions=200, trial_function=synthetic_trial)
    text = judge_heldout(demo_path, tmp_path / "study.json", tmp_path, trial_function=synthetic_trial)
    data = json.loads((tmp_path / "study.json").read_text())
    best = next(t for t in data["trials"] if t["number"] == data["best_trial"])

    def outcomes(condition, overrides):
        return [inserts(spec) for spec in unit_specs("d", "", HELDOUT_SEEDS, condition, overrides)]

    tuned, hand, replay = outcomes("normal", best["overrides"]), outcomes("normal", {"time_warp": {"p_tau": 20.0}}), \
        outcomes("replay", {})
    for name, a, b in (("tuned vs p_tau x2", tuned, hand), ("tuned vs replay", tuned, replay),
                       ("p_tau x2 vs replay", hand, replay)):
        b_count, c_count, p = mcnemar_exact(a, b)
        assert f"| {name} | {b_count} / {c_count} | {p:.3g} |" in text
    assert f"| replay | {sum(replay)}/40" in text
    assert len(TrialCache(tmp_path / "heldout_trials.jsonl").records) == 120


def test_a_study_of_another_demonstration_is_refused(demo_path, tmp_path):
    run_tuning(demo_path, tmp_path, budget=1, max_executions=4, trial_function=synthetic_trial, demo_sha256="0" * 64)
    with pytest.raises(dlomimic.ParameterError, match="is a study of another demonstration"):
        run_tuning(demo_path, tmp_path, budget=1, trial_function=synthetic_trial)
