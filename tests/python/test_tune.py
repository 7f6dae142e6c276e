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
from dlomimic.experiments.tune import (DIRECTIONS, HELDOUT_SEEDS, TRAINING_SEEDS, format_heldout, heldout_outcomes,
                                       heldout_specs, judge_heldout, load_study, run_tuning, unit_specs)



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


def test_the_median_pruner_stops_trials_below_the_median_of_the_finished_ones(demo_path, tmp_path):
    """A trial is pruned on partial units (fewer than the 20 training units) only when its running
    value at that step is below the median of the complete trials' values at the same step (the
    median rule recomputed here from study.json), never before 4 units (the warm-up)."""
    import statistics

    def graded_trial(spec: TrialSpec) -> dict:
        """Early seeds need a large p_tau; the peak force grows with p_k: no two trials tie."""
        p_tau, p_k = spec.options.control.warp().p_tau, spec.options.control.admittance("normal").p_k
        ok = p_tau >= 40.0 - 3.0 * spec.seed
        return dict(synthetic_trial(spec), constraint_2=ok, success=ok, peak_force_n=30.0 + 0.01 * p_k + spec.seed)

    run_tuning(demo_path, tmp_path, budget=14, max_executions=1000, trial_function=graded_trial)
    data = json.loads((tmp_path / "study.json").read_text())
    complete = [t for t in data["trials"] if t["state"] == "COMPLETE"]
    pruned = [t for t in data["trials"] if t["state"] == "PRUNED"]
    assert pruned, [t["state"] for t in data["trials"]]
    for trial in pruned:
        step = max(trial["intermediate"], key=int)
        assert 4 <= int(step) < 20 and trial["executions"] == int(step)
        earlier = [t for t in complete if t["number"] < trial["number"]]
        assert len(earlier) >= 4
        assert trial["intermediate"][step] < statistics.median(t["intermediate"][step] for t in earlier)


def test_ctrl_c_keeps_every_finished_trial_and_a_second_call_continues(demo_path, tmp_path):
    """Ctrl-C during a trial: the KeyboardInterrupt propagates, study.json is written with the
    trials finished before it, their units stay in trials.jsonl, and the next call continues the
    SQLite study without executing any of them again."""
    calls = []

    def interrupted_after_50(spec):
        calls.append(spec.key)
        if len(calls) > 50:
            raise KeyboardInterrupt
        return synthetic_trial(spec)

    with pytest.raises(KeyboardInterrupt):
        run_tuning(demo_path, tmp_path, budget=10, max_executions=1000, trial_function=interrupted_after_50)
    data = json.loads((tmp_path / "study.json").read_text())
    finished = [t for t in data["trials"] if t["state"] in ("COMPLETE", "PRUNED")]
    assert finished and sum(t["executions"] for t in finished) <= 50
    lines = TrialCache(tmp_path / "trials.jsonl").records
    assert len(lines) == 50 and set(lines) == set(calls[:50])
    again = run_tuning(demo_path, tmp_path, budget=1, max_executions=1000,
                       trial_function=lambda spec: synthetic_trial(spec) if spec.key not in lines else refuse(spec))
    assert [t.number for t in again.trials if t.state.name in ("COMPLETE", "PRUNED")][:len(finished)] == \
        [t["number"] for t in finished]


def test_a_trial_left_running_by_a_killed_process_is_marked_failed(demo_path, tmp_path, caplog):
    """A kill (not Ctrl-C) leaves the trial RUNNING in study.db; the next call marks it FAIL, keeps
    its executed units counted, and searches on."""
    import optuna

    run_tuning(demo_path, tmp_path, budget=1, max_executions=1000, trial_function=synthetic_trial)
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    killed = optuna.load_study(study_name="gains", storage=storage).ask()  # what a killed process leaves
    killed.set_user_attr("executions", 3)
    with caplog.at_level("WARNING", logger="dlomimic.experiments.tune"):
        study = run_tuning(demo_path, tmp_path, budget=1, max_executions=1000, trial_function=synthetic_trial)
    assert [t.state.name for t in study.trials][killed.number] == "FAIL"
    assert not [t for t in study.trials if t.state.name == "RUNNING"] and len(study.trials) == 3
    assert f"trial {killed.number} was left running by a killed process (3 units executed)" in caplog.text
    data = json.loads((tmp_path / "study.json").read_text())
    assert data["trials"][killed.number]["state"] == "FAIL" and data["trials"][killed.number]["executions"] == 3
    assert [t.state.name for t in load_study(tmp_path / "study.json").trials][killed.number] == "FAIL"


def test_load_study_gives_optuna_the_exported_trials(demo_path, tmp_path):
    run_tuning(demo_path, tmp_path, budget=6, max_executions=1000, trial_function=synthetic_trial)
    data = json.loads((tmp_path / "study.json").read_text())
    study = load_study(tmp_path / "study.json")
    assert [(t.state.name, t.params, t.value) for t in study.trials] == \
        [(t["state"], t["factors"], t["value"]) for t in data["trials"]]
    assert [dict(t.intermediate_values) for t in study.trials] == \
        [{int(k): v for k, v in t["intermediate"].items()} for t in data["trials"]]
    assert study.best_trial.params == next(t for t in data["trials"] if t["number"] == data["best_trial"])["factors"]


def test_heldout_outcomes_from_lines_and_a_missing_unit(demo_path, tmp_path):
    """The held-out report from a small fixture of lines: each unit's outcome is its line's, and a
    unit without a line is named."""
    run_tuning(demo_path, tmp_path, budget=1, max_executions=1000, trial_function=synthetic_trial)
    specs = heldout_specs(tmp_path / "study.json")
    assert [len(group) for group in specs.values()] == [40, 40, 40]
    records = [{"key": spec.key, "result": synthetic_trial(spec)} for group in specs.values() for spec in group]
    outcomes = heldout_outcomes(tmp_path / "study.json", records)
    assert outcomes == {name: [inserts(spec) for spec in group] for name, group in specs.items()}
    text = format_heldout(tmp_path / "study.json", outcomes)
    assert f"| replay | {sum(outcomes['replay'])}/40" in text
    with pytest.raises(dlomimic.ParameterError, match=r"lack 1 of the 40 units of 'tuned' \(first: seed 10 x\+\)"):
        heldout_outcomes(tmp_path / "study.json", records[1:])


def test_the_committed_lines_alone_replay_the_search_on_a_fresh_machine(demo_path, tmp_path):
    """No study.db, only the trial lines (docs/results/tuning/trials.jsonl copied to a new OUT): the
    seeded sampler proposes the same trials, each finds its units in the cache, and the values are
    the same, with no execution."""
    first = run_tuning(demo_path, tmp_path / "first", budget=4, max_executions=1000, trial_function=synthetic_trial)
    (tmp_path / "fresh").mkdir()
    (tmp_path / "fresh" / "trials.jsonl").write_bytes((tmp_path / "first" / "trials.jsonl").read_bytes())
    again = run_tuning(demo_path, tmp_path / "fresh", budget=4, max_executions=1000, trial_function=refuse)
    assert [(t.params, t.value, t.state) for t in again.trials] == [(t.params, t.value, t.state) for t in first.trials]
