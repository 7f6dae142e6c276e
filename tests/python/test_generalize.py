"""The generalization study (`dlomimic.experiments.generalize`, `dlomimic experiment generalize`) on a
synthetic trial function whose tolerated window is known per seed: the bisection finds each unit's
limit to the grid step, the fixed points' rates and McNemar tests are those of the window, the keys
spell the scene as absolute values (the demonstrated scene's trial has no scene key), a second run
executes nothing and the report from the lines alone is the run's."""
from __future__ import annotations

import json

import numpy as np
import pytest

import dlomimic
from dlomimic.experiments.cache import TrialCache
from dlomimic.experiments.generalize import BASE_OF, PROPERTIES, VARIANTS, generalize_report, run_generalize, variant_spec
from dlomimic.experiments.stats import mcnemar_exact

#: The demonstrated scene's values the window below is written against (checked in the test).
NOMINAL = {"tube_bending_stiffness": 0.25, "tube_mass": 1.25, "tube_friction": 0.8, "wall_gap": 0.05}


def window(spec) -> bool:
    """Both constraints inserted: stiffness x0.2 .. x(4 + seed), mass up to x2.5, friction from
    0.3 + 0.05 seed, a gap from 46 mm (44 mm with the settle phase); the replay also needs the
    demonstrated gap and at most x2."""
    value = {**NOMINAL, **spec.options.scene}
    stiffness = value["tube_bending_stiffness"] / NOMINAL["tube_bending_stiffness"]
    gap = 0.044 if spec.options.control.settle else 0.046  # the settle phase tolerates a tighter gap
    ok = (0.2 <= stiffness <= 4 + spec.seed and value["tube_mass"] <= 2.5 * NOMINAL["tube_mass"]
          and value["tube_friction"] >= 0.3 + 0.05 * spec.seed and value["wall_gap"] >= gap)
    if spec.condition == "replay":
        ok = ok and value["wall_gap"] >= 0.05 and stiffness <= 2
    return ok


def synthetic_trial(spec) -> dict:
    ok = window(spec)
    return {"constraint_1": True, "constraint_2": ok, "success": ok, "time_s": 100.0, "peak_force_n": 10.0,
            "status": "done", "reason": "done", "condition": spec.condition, "seed": spec.seed}


def refuse(spec) -> dict:
    raise AssertionError(f"resumed run executed {spec!r}")


@pytest.fixture(scope="module")
def study(demo_path, tmp_path_factory):
    assert {k: dlomimic.Demonstration.load(demo_path).scene[k] for k in NOMINAL} == NOMINAL
    out = tmp_path_factory.mktemp("generalize")
    report = run_generalize(demo_path, out, trials=3, bisect_trials=3, points=4, trial_function=synthetic_trial)
    return out, report


def test_each_unit_limit_is_the_last_grid_value_inside_its_window(study, demo_path):
    _, report = study
    assert len(report.limits) == 3 * len(PROPERTIES) * 2  # seeds x properties x sides, the best variant only
    for limit in report.limits:
        nominal = NOMINAL[limit.field]
        end = {"tube_bending_stiffness": (0.05 * nominal, 20 * nominal), "tube_mass": (0.25 * nominal, 4 * nominal),
               "tube_friction": (0.2, 1.5), "wall_gap": (0.041, 0.08)}[limit.field][limit.side == "high"]
        grid = (np.geomspace(nominal, end, 5) if PROPERTIES[limit.field].log else np.linspace(nominal, end, 5))
        inside = [window(variant_spec("d", "", "best", limit.seed, {} if i == 0 else {limit.field: float(f"{v:.6g}")}))
                  for i, v in enumerate(grid)]
        last = max((i for i, ok in enumerate(inside) if ok), default=None)
        assert limit.last_success == pytest.approx(grid[last], rel=1e-5)
        first_failure = None if last == len(grid) - 1 else grid[last + 1]
        assert limit.first_failure == pytest.approx(first_failure, rel=1e-5) if first_failure else \
            limit.first_failure is None
    assert not report.violations


def test_fixed_points_rates_and_mcnemar_are_the_windows(study):
    _, report = study
    assert len(report.rows) == sum(len(p.fixed) for p in PROPERTIES.values()) * len(VARIANTS)
    for row in report.rows:
        outcomes = {variant: [window(variant_spec("d", "", variant, s, {row.field: row.value})) for s in range(3)]
                    for variant in VARIANTS}
        assert (row.rate.successes, row.rate.trials) == (sum(outcomes[row.variant]), 3)
        if row.variant == "replay":
            assert row.mcnemar is None
        else:
            assert row.mcnemar == mcnemar_exact(outcomes[row.variant], outcomes["replay"])
        assert sum(count for _, count in row.failures) == 3 - row.rate.successes


def test_each_fix_is_compared_with_the_variant_it_adds_to_on_the_paired_units(study):
    _, report = study
    assert BASE_OF == {"settled": "best", "settled_height": "best"}
    points = [(None, None)] + [(name, PROPERTIES[name].absolute(v, NOMINAL)) for name in PROPERTIES
                               for v in PROPERTIES[name].fixed]
    compared = [(variant, name, value) for variant in BASE_OF for name, value in points]
    assert [(c.variant, c.field, c.base, c.units) for c in report.comparisons] == [
        (variant, name, "best", 3) for variant, name, _ in compared]
    for c, (variant, name, value) in zip(report.comparisons, compared):
        scene = {} if name is None else {name: value}
        mine = [window(variant_spec("d", "", variant, s, scene)) for s in range(3)]
        theirs = [window(variant_spec("d", "", "best", s, scene)) for s in range(3)]
        assert (c.successes, c.base_successes, c.mcnemar) == (sum(mine), sum(theirs), mcnemar_exact(mine, theirs))
    gap = [c for c in report.comparisons if c.field == "wall_gap" and c.label == "wall_gap 0.045 m"][0]
    assert gap.mcnemar[:2] == (3, 0)  # only the settle phase inserts at 45 mm in the window


def test_keys_spell_the_scene_as_absolute_values(study):
    out, _ = study
    keys = [json.loads(record["key"]) for record in TrialCache(out / "trials.jsonl").records.values()]
    stiff = [k for k in keys if k.get("scene") == {"tube_bending_stiffness": 2.5}]  # x10 of 0.25
    assert {k["condition"] for k in stiff} == {"replay", "zero", "normal"}
    best = [k for k in stiff if k.get("register_references") and not k.get("settle")]
    assert len(best) == 3 and all(k["time_warp"] == {"p_tau": 20.0} for k in best)
    settled = [k for k in stiff if k.get("settle")]
    assert len(settled) == 6 and all(k["time_warp"] == {"p_tau": 20.0} and k["register_references"] for k in settled)
    assert sorted(k.get("carry", "relative") for k in settled) == ["height"] * 3 + ["relative"] * 3
    # the demonstrated scene: every variant's plain trial of each seed (the bisections' index 0 among them)
    plain = [k for k in keys if "scene" not in k]

    def unit_free(key: dict) -> str:
        return json.dumps({f: v for f, v in key.items() if f != "seed"}, sort_keys=True)

    variants = [unit_free(json.loads(variant_spec("", plain[0]["demo_sha256"], name, 0, {}).key)) for name in VARIANTS]
    assert sorted(unit_free(k) for k in plain) == sorted(variants * 3)
    assert {k["vision_axis"] for k in keys} == {"tube"}  # the default axis, named in every key


def test_the_report_reads_the_lines_of_its_axis_only(study, demo_path):
    out, report = study
    records = TrialCache(out / "trials.jsonl").records.values()
    scene = dlomimic.Demonstration.load(demo_path).scene
    sha = report.info["demo_sha256"]
    assert generalize_report(records, scene, demo_sha256=sha, points=4, vision_axis="tube").rows == report.rows
    marker = generalize_report(records, scene, demo_sha256=sha, points=4, vision_axis="marker")
    assert marker.rows == [] and marker.limits == []


def test_a_second_run_executes_nothing_and_the_lines_alone_give_the_report(study, demo_path):
    out, report = study
    again = run_generalize(demo_path, out, trials=3, bisect_trials=3, points=4, trial_function=refuse)
    from_lines = generalize_report(TrialCache(out / "trials.jsonl").records.values(),
                                   dlomimic.Demonstration.load(demo_path).scene,
                                   demo_sha256=report.info["demo_sha256"], points=4)
    assert again.rows == report.rows == from_lines.rows and again.limits == from_lines.limits == report.limits
    assert {p.name for p in out.iterdir()} >= {"generalize.md", "generalize.csv", "generalize.png", "trials.jsonl"}
    text = (out / "generalize.md").read_text()
    assert "| wall_gap | 0.045 m (0.045) | normal | 0/3" in text


def test_the_figure_has_one_panel_per_property_with_the_rates(study):
    from dlomimic.figures import plot_generalize

    _, report = study
    figure = plot_generalize(report)
    axes = figure.axes
    assert [a.get_xlabel() for a in axes] == ["tube_bending_stiffness (x demonstrated)", "tube_mass (x demonstrated)",
                                              "tube_friction", "wall_gap [m]"]
    gap = axes[3]
    best = [c for c in gap.containers if c.get_label() == "best"][0].lines[0]
    points = sorted([(r.value, r.rate.rate) for r in report.rows if (r.field, r.variant) == ("wall_gap", "best")]
                    + [(NOMINAL["wall_gap"], report.nominal["best"].rate)])  # the bisections' plain trials
    assert list(best.get_ydata()) == [rate for _, rate in points] and len(points) == 3


def test_bad_names_are_refused(demo_path, tmp_path):
    with pytest.raises(dlomimic.ParameterError, match=r"^properties must be distinct names among"):
        run_generalize(demo_path, tmp_path, properties=["tube_colour"], trial_function=refuse)
    with pytest.raises(dlomimic.ParameterError, match=r"^points must be an int >= 1; got 0$"):
        run_generalize(demo_path, tmp_path, points=0, trial_function=refuse)
