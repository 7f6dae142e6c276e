"""The tuned gains at the generalization study's hardest points (`dlomimic.experiments.tune_hardest`)
on synthetic trial functions whose outcomes are known: the points are the two where the study's
best variant inserts least often (recomputed from the synthetic window), the tuned trials carry the
study's best trial and the scene of the point, the McNemar tests pair them with the study's lines
of the same seed, a second call executes nothing, and bad input names what was wrong."""
from __future__ import annotations

import json

import pytest

import dlomimic
from dlomimic.experiments.cache import TrialCache
from dlomimic.experiments.generalize import PROPERTIES, run_generalize, variant_spec
from dlomimic.experiments.stats import RateSummary, mcnemar_exact
from dlomimic.experiments.trials import TrialSpec
from dlomimic.experiments.tune import run_tuning
from dlomimic.experiments.tune_hardest import judge_hardest

SEEDS = range(4)


def study_window(spec) -> bool:
    """The generalization study's units: the stiff tube (x10) fails every seed but 3, the sticky
    one (1.2) seeds 0 and 1, the 45 mm gap seed 0; the replay fails only the stiff tube."""
    scene = spec.options.scene
    stiffness = scene.get("tube_bending_stiffness", 0.25) / 0.25
    if spec.condition == "replay":
        return stiffness < 5
    return not ((stiffness > 5 and spec.seed != 3) or (scene.get("tube_friction", 0.8) > 1.0 and spec.seed < 2)
                or (scene.get("wall_gap", 0.05) < 0.047 and spec.seed == 0))


def tuned_window(spec) -> bool:
    """The tuned setting (a large p_k): inserts the stiff tube on odd seeds, the sticky one always."""
    if "tube_bending_stiffness" in spec.options.scene:
        return spec.seed % 2 == 1
    return True


def outcome(ok: bool) -> dict:
    return {"constraint_1": True, "constraint_2": ok, "success": ok, "time_s": 100.0, "peak_force_n": 10.0,
            "status": "done", "reason": "done"}


def search_trial(spec) -> dict:
    return outcome(spec.seed % 2 == 0)


def tuned_trial(spec) -> dict:
    assert spec.options.control.register_references and spec.condition == "normal"
    return outcome(tuned_window(spec))


def refuse(spec) -> dict:
    raise AssertionError(f"executed {spec!r} again")


@pytest.fixture(scope="module")
def judged(demo_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("hardest")
    run_generalize(demo_path, out / "generalize", trials=len(SEEDS), parts=("fixed",),
                   trial_function=lambda spec: outcome(study_window(spec)))
    # Lines the ranking must not read: the marker-only axis and another demonstration, failing the
    # heavy tube (mass x2) on every seed.
    scene = dlomimic.Demonstration.load(demo_path).scene
    heavy = {"tube_mass": PROPERTIES["tube_mass"].absolute(2.0, scene)}
    cache = TrialCache(out / "generalize" / "trials.jsonl")
    sha = json.loads(next(iter(cache.records.values()))["key"])["demo_sha256"]
    for seed in SEEDS:
        cache.append(variant_spec(demo_path, sha, "best", seed, heavy, "marker"), outcome(False), 1.0)
        cache.append(variant_spec(demo_path, "0" * 64, "best", seed, heavy), outcome(False), 1.0)
    run_tuning(demo_path, out / "tuning", budget=2, max_executions=60, trial_function=search_trial)
    study_json = out / "tuning" / "study.json"
    text = judge_hardest(demo_path, study_json, out / "generalize", out / "tuning", trials=len(SEEDS),
                         trial_function=tuned_trial)
    return out, study_json, text


def test_the_points_are_where_the_best_variant_inserts_least(judged, demo_path):
    scene = dlomimic.Demonstration.load(demo_path).scene
    rates = [(sum(study_window(variant_spec("", "", "best", seed, {name: PROPERTIES[name].absolute(v, scene)}))
                  for seed in SEEDS), name, PROPERTIES[name].absolute(v, scene))
             for name in PROPERTIES for v in PROPERTIES[name].fixed]
    expected = [(name, value) for _, name, value in sorted(rates, key=lambda r: r[0])[:2]]
    assert expected == [("tube_bending_stiffness", 2.5), ("tube_friction", 1.2)]  # the window's two worst
    out, study_json, text = judged
    lines = TrialCache(out / "tuning" / "hardest_trials.jsonl").records.values()
    assert len(lines) == 2 * len(SEEDS)
    keys = [json.loads(record["key"]) for record in lines]
    assert {tuple(k["scene"].items()) for k in keys} == {((name, value),) for name, value in expected}
    data = json.loads(study_json.read_text())
    best = next(t for t in data["trials"] if t["number"] == data["best_trial"])
    for key in keys:
        spec = TrialSpec.from_dict(dict(key, demo="any.h5"))
        assert spec.options.control.params == best["overrides"]["params"]
        assert spec.options.perturbation.base_error == 0.01 and spec.options.perturbation.direction == "box"
    assert "tube_bending_stiffness = x10: 1/4" in text and "tube_friction = 1.2: 2/4" in text


def test_the_rates_and_mcnemar_pair_the_tuned_trials_with_the_study_lines(judged):
    _, _, text = judged
    for field, value, label in (("tube_bending_stiffness", 2.5, "x10"), ("tube_friction", 1.2, "1.2")):
        tuned = [tuned_window(variant_spec("", "", "best", s, {field: value})) for s in SEEDS]
        assert f"| {field} {label} | tuned | {RateSummary.of(tuned)} |" in text
        for variant in ("best", "replay"):
            other = [study_window(variant_spec("", "", variant, s, {field: value})) for s in SEEDS]
            b, c, p = mcnemar_exact(tuned, other)
            assert f"| {field} {label} | {variant} | {RateSummary.of(other)} | {b} / {c}, p = {p:.3f} (4 pairs) |" in text


def test_a_second_call_executes_nothing_and_given_points_replace_the_hardest(judged, demo_path):
    out, study_json, text = judged
    assert judge_hardest(demo_path, study_json, out / "generalize", out / "tuning", trials=len(SEEDS),
                         trial_function=refuse) == text
    given = judge_hardest(demo_path, study_json, out / "generalize", out / "tuning", trials=len(SEEDS),
                          points=[("tube_friction", 1.2)], trial_function=refuse)
    assert "tube_friction 1.2 | tuned" in given and "tube_bending_stiffness x10" not in given
    assert "least often" not in given


def test_bad_input_is_named(judged, demo_path, tmp_path):
    out, study_json, _ = judged
    with pytest.raises(dlomimic.ParameterError, match="points must be distinct"):
        judge_hardest(demo_path, study_json, out / "generalize", tmp_path, trial_function=refuse,
                      points=[("tube_friction", 1.2), ("tube_friction", 1.2000001)])
    with pytest.raises(dlomimic.ParameterError, match=r"on the tube axis have 0 fixed points of 'best'"):
        judge_hardest(demo_path, study_json, out / "generalize", tmp_path, trial_function=refuse,
                      demo_sha256="1" * 64)
    empty = tmp_path / "study.json"
    empty.write_text(json.dumps(dict(json.loads(study_json.read_text()), best_trial=None)))
    with pytest.raises(dlomimic.ParameterError, match="no finished trial to judge"):
        judge_hardest(demo_path, empty, out / "generalize", tmp_path, trial_function=refuse)
    with pytest.raises(dlomimic.ParameterError, match="does not exist"):
        judge_hardest(demo_path, study_json, tmp_path / "none", tmp_path, trial_function=refuse)
    with pytest.raises(dlomimic.ParameterError, match="points must be"):
        judge_hardest(demo_path, study_json, out / "generalize", tmp_path, points=[("tube_colour", 1.0)],
                      trial_function=refuse)
    with pytest.raises(dlomimic.ParameterError, match="trials must be"):
        judge_hardest(demo_path, study_json, out / "generalize", tmp_path, trials=0, trial_function=refuse)


def cli_trial(spec) -> dict:
    """The command's trials: the held-out units (30 mm) as the search's, the points as the tuned ones."""
    return tuned_trial(spec) if spec.options.scene else search_trial(spec)


def test_the_command_runs_the_held_out_units_then_the_points(judged, demo_path, tmp_path, capsys):
    from dlomimic import cli

    out, study_json, _ = judged
    argv = ["experiment", "tune-judge", "--demo", str(demo_path), "--study", str(study_json), "--out", str(tmp_path),
            "--generalize", str(out / "generalize"), "--point", "tube_bending_stiffness=x10", "--point-trials", "2",
            "--no-progress", "--trial-function", "test_tune_hardest:cli_trial"]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "hardest.md" in printed and "heldout.md" in printed
    assert len(TrialCache(tmp_path / "heldout_trials.jsonl").records) == 120
    (key,) = {json.loads(r["key"])["scene"]["tube_bending_stiffness"]
              for r in TrialCache(tmp_path / "hardest_trials.jsonl").records.values()}
    assert key == 2.5 and "| tube_bending_stiffness x10 | tuned | 1/2" in (tmp_path / "hardest.md").read_text()
    assert cli.main(argv[:argv.index("--generalize")] + argv[argv.index("--point"):]) == 2  # --point alone
    assert "--point needs --generalize" in capsys.readouterr().err
    refused = [a if a != "test_tune_hardest:cli_trial" else "test_tune_hardest:refuse" for a in argv]
    fresh = tmp_path / "fresh"
    refused[refused.index(str(tmp_path))] = str(fresh)
    for wrong, message in ((["--generalize", str(tmp_path / "none")], "does not exist"),
                           (["--point", "tube_radius=0.02"], "--point expects FIELD=VALUE with FIELD one of")):
        args = list(refused)
        args[args.index(wrong[0]) + 1] = wrong[1]
        assert cli.main(args) == 2  # before any held-out unit runs (refuse would raise)
        assert message in capsys.readouterr().err
    assert not fresh.exists()
