"""The tolerance study (dlomimic.experiments.tolerance): bisection, resume, shared trial lines, its
statistics and its files, with stand-in trials of a known per-seed tolerance
(experiment_trial_double.threshold_trial / island_trial). The Wilcoxon test itself is checked in
test_experiments.py, the failure labels in test_failures.py."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.stats

import dlomimic
from dlomimic.experiments import ExperimentError, TrialSpec, run_robustness, run_tolerance
from dlomimic.experiments.stats import mcnemar_exact, wilcoxon_signed_rank
from dlomimic.experiments.bisection import DEFAULT_GRID, Bisection, max_probes
from dlomimic.experiments.tolerance_files import read_tolerance_report
from dlomimic.experiments.tolerance_report import POOLED
from dlomimic.experiments.tolerance_units import Variant
from dlomimic.cli.text import parse_grid

from experiment_trial_double import TOLERANCE_STEP, island_trial, known_tolerance_index, threshold_trial
from figure_data import assert_written, spy_on_figures
from dlomimic.execution.options import ControlOptions, RunOptions
from dlomimic.experiments.trials import TrialOptions

CONDITIONS = ("zero", "normal", "high", "replay")
DIRECTIONS = ("x+", "x-")


@pytest.fixture()
def demo(tmp_path):
    path = tmp_path / "demo.h5"
    with h5py.File(path, "w") as f:  # the stand-ins never read it; the trial key digests it
        f.create_dataset("content", data=np.frombuffer(b"tolerance", dtype=np.uint8))
    return path


def expected_index(condition, seed, direction, grid_size=len(DEFAULT_GRID)):
    """The tolerance index the bisection must find: the known one, capped at the grid's top."""
    return min(known_tolerance_index(condition, seed, direction), grid_size - 1)


def lines(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


class Counting:
    """A trial function that records the keys it ran (in-process runs only)."""

    def __init__(self, function=threshold_trial, fail_after=None):
        self.function, self.fail_after, self.keys = function, fail_after, []

    def __call__(self, spec):
        if self.fail_after is not None and len(self.keys) >= self.fail_after:
            raise RuntimeError("killed")
        self.keys.append(spec.key)
        return self.function(spec)


# --- the bisection --------------------------------------------------------------------------------

def test_bisection_finds_the_known_tolerance_in_log2_probes(demo, tmp_path):
    report = run_tolerance(demo, tmp_path / "t", conditions=CONDITIONS, trials=6, trial_function=threshold_trial)
    assert len(report.units) == 4 * 6 * 2 and all(u.complete for u in report.units)
    seen = set()
    for unit in report.units:
        k = expected_index(unit.variant.condition, unit.seed, unit.direction)
        seen.add(k)
        assert unit.tolerance_index == k, (unit.variant.label, unit.seed, unit.direction)
        # 17 grid points, 18 possible answers: 4 or 5 probes (floor and ceil of log2 18).
        assert 4 <= len(unit.bisection.probes) <= 5 == math.ceil(math.log2(18)) == max_probes(17)
        probed = dict(unit.bisection.probes)
        # The certificate: an insertion at the tolerance and a failure one grid step above it.
        assert probed.get(k, True) is True and probed.get(k + 1, False) is False
        assert (k == -1 or k in probed) and (k == 16 or k + 1 in probed)
    assert {-1, 16} <= seen  # both ends of the grid occur (below it, censored at its top)
    trial_lines = lines(tmp_path / "t" / "trials.jsonl")
    assert len(trial_lines) == sum(len(u.bisection.probes) for u in report.units)
    # Every probe is the robustness study's trial at that magnitude and direction.
    first = trial_lines[0]["spec"]
    assert first["base_error"] == 0.04 and first["error_direction"] in DIRECTIONS
    rows = list(csv.DictReader((tmp_path / "t" / "tolerance.csv").open()))
    assert len(rows) == len(report.units)
    for row in rows:
        k = expected_index(row["condition"], int(row["seed"]), row["direction"])
        assert float(row["tolerance_m"]) == pytest.approx(0.005 * k) and row["below_grid"] == str(int(k == -1))


def test_a_grid_of_seven_points_takes_exactly_three_probes(demo, tmp_path):
    grid = parse_grid("0.02:0.05:0.005")
    assert grid == (0.02, 0.025, 0.03, 0.035, 0.04, 0.045, 0.05)
    report = run_tolerance(demo, tmp_path / "t", grid=grid, conditions=("normal", "high"), trials=8,
                           trial_function=threshold_trial)
    for unit in report.units:  # 8 = 2^3 answers: every one is 3 probes away
        assert len(unit.bisection.probes) == 3
        k = known_tolerance_index(unit.variant.condition, unit.seed, unit.direction)
        expected = max(-1, min(len(grid) - 1, math.floor((k * 0.005 - 0.02) / 0.005 + 1e-9)))
        assert unit.tolerance_index == expected


def test_bisection_object_checks_the_index_it_is_given():
    bisection = Bisection(17)
    assert bisection.next_index() == 8 and bisection.remaining == 5
    bisection.record(8, False)
    assert bisection.next_index() == 3
    with pytest.raises(dlomimic.ParameterError, match=r"expected the outcome at index 3, got 8"):
        bisection.record(8, True)


def test_an_interrupted_study_resumes_without_running_a_probe_twice(demo, tmp_path):
    killed = Counting(fail_after=30)
    with pytest.raises(ExperimentError, match=r"failed: RuntimeError: killed"):
        run_tolerance(demo, tmp_path / "t", conditions=("normal", "replay"), trials=5, trial_function=killed)
    before = {line["key"] for line in lines(tmp_path / "t" / "trials.jsonl")}
    assert len(before) == 30
    resumed = Counting()
    report = run_tolerance(demo, tmp_path / "t", conditions=("normal", "replay"), trials=5, trial_function=resumed)
    assert resumed.keys and not set(resumed.keys) & before and len(resumed.keys) == len(set(resumed.keys))
    fresh = run_tolerance(demo, tmp_path / "fresh", conditions=("normal", "replay"), trials=5,
                          trial_function=threshold_trial)
    assert [(u.variant, u.seed, u.direction, u.bisection.probes) for u in report.units] == \
        [(u.variant, u.seed, u.direction, u.bisection.probes) for u in fresh.units]
    assert {line["key"] for line in lines(tmp_path / "t" / "trials.jsonl")} == \
        {line["key"] for line in lines(tmp_path / "fresh" / "trials.jsonl")}
    again = Counting()
    run_tolerance(demo, tmp_path / "t", conditions=("normal", "replay"), trials=5, trial_function=again)
    assert again.keys == []  # a finished study runs nothing


def test_tolerance_and_robustness_share_their_trial_lines(demo, tmp_path):
    out = tmp_path / "shared"
    robustness = Counting()
    run_robustness(demo, out, magnitudes=[0.04, 0.06], conditions=["normal"], trials=3, direction="x+",
                   trial_function=robustness)
    assert len(robustness.keys) == 6
    tolerance = Counting()
    report = run_tolerance(demo, out, conditions=["normal"], trials=3, directions=["x+"], trial_function=tolerance)
    # Every unit's first probe is 40 mm, which the robustness run holds: not run again.
    ran = [TrialSpec.from_dict(line["spec"]) for line in lines(out / "trials.jsonl") if line["key"] in tolerance.keys]
    assert all(spec.perturbation_model().base_error != 0.04 for spec in ran)
    assert not set(tolerance.keys) & set(robustness.keys)
    assert all(u.tolerance_index == expected_index("normal", u.seed, "x+") for u in report.units)
    # And the other way: a robustness run at errors the bisections probed runs nothing.
    probed = sorted({TrialSpec.from_dict(line["spec"]).perturbation_model().base_error for line in lines(out / "trials.jsonl")
                     if TrialSpec.from_dict(line["spec"]).seed == 0})
    again = Counting()
    run_robustness(demo, out, magnitudes=probed, conditions=["normal"], trials=1, direction="x+",
                   trial_function=again)
    assert again.keys == []


def test_a_non_monotone_outcome_is_reported(demo, tmp_path):
    out = tmp_path / "island"
    run_tolerance(demo, out, conditions=["normal"], trials=4, directions=["x+"], trial_function=island_trial)
    # The bisection alone never sees it; a robustness run over the whole grid does.
    run_robustness(demo, out, magnitudes=list(DEFAULT_GRID), conditions=["normal"], trials=4, direction="x+",
                   trial_function=island_trial)
    report = read_tolerance_report(out, directions=["x+"])
    for unit in report.units:
        k = known_tolerance_index("normal", unit.seed, "x+")
        island = round((k + 4) * 0.005, 9)
        expected = [] if island > 0.08 + 1e-9 else [(round((k + j) * 0.005, 9), island) for j in (1, 2, 3)
                                                    if (k + j) * 0.005 >= -1e-9]
        assert [(round(f, 9), round(s, 9)) for f, s in unit.violations] == expected, unit.seed
    assert any(unit.violations for unit in report.units)
    from dlomimic.experiments.tolerance_files import format_tolerance

    text = format_tolerance(report)
    assert "The assumption was seen violated in" in text
    unit = next(u for u in report.units if u.violations)
    f, s = unit.violations[0]
    assert f"- normal seed {unit.seed} x+: fails at {f * 1000:g} mm, inserts at {s * 1000:g} mm" in text


# --- statistics -----------------------------------------------------------------------------------

def test_report_statistics_against_the_known_tolerances(demo, tmp_path):
    seeds = range(10)
    report = run_tolerance(demo, tmp_path / "t", conditions=CONDITIONS, trials=10, trial_function=threshold_trial)
    variants = {v.condition: v for v in report.variants}
    for condition in CONDITIONS:
        for direction in DIRECTIONS + (POOLED,):
            dirs = DIRECTIONS if direction == POOLED else (direction,)
            known = [expected_index(condition, s, d) for s in seeds for d in dirs]
            metres = [0.005 * k for k in known]
            summary = report.summary(variants[condition], direction)
            assert summary.units == len(known)
            assert (summary.q1_m, summary.median_m, summary.q3_m) == pytest.approx(
                tuple(np.percentile(metres, [25, 50, 75])), abs=1e-12)
            assert summary.below_grid == known.count(-1) and summary.above_grid == known.count(16)
            for i, rate in enumerate(report.curve(variants[condition], direction)):
                successes = sum(k >= i for k in known)
                ci = scipy.stats.binomtest(successes, len(known)).proportion_ci(method="wilson")
                assert (rate.successes, rate.trials) == (successes, len(known))
                assert (rate.low, rate.high) == (pytest.approx(ci.low, abs=1e-12), pytest.approx(ci.high, abs=1e-12))
    # Wilcoxon of high against normal, per direction, on the known tolerances in mm.
    for direction in DIRECTIONS:
        high = [5.0 * expected_index("high", s, direction) for s in seeds]
        normal = [5.0 * expected_index("normal", s, direction) for s in seeds]
        result = report.wilcoxon(variants["high"], direction)
        assert result == wilcoxon_signed_rank(high, normal) and result.pairs == 10
        assert result.p_normal == pytest.approx(
            scipy.stats.wilcoxon(high, normal, zero_method="pratt", method="approx").pvalue, rel=1e-12)
    assert report.wilcoxon(variants["normal"], "x+") is None  # the reference itself
    # The target: the smallest grid error where replay (both directions) inserts in at most half.
    replay = [expected_index("replay", s, d) for s in seeds for d in DIRECTIONS]
    target = next(i for i in range(17) if sum(k >= i for k in replay) <= len(replay) / 2)
    (row,) = report.target()
    assert row["error_m"] == DEFAULT_GRID[target]
    for entry in row["conditions"]:
        condition = entry["label"]
        known = [expected_index(condition, s, d) for s in seeds for d in DIRECTIONS]
        assert entry["rate"].successes == sum(k >= target for k in known)
        assert entry["reaches_90"] == (entry["rate"].rate >= 0.9)
        if condition != "normal":
            normal = [expected_index("normal", s, d) for s in seeds for d in DIRECTIONS]
            assert entry["mcnemar"] == mcnemar_exact([k >= target for k in known], [k >= target for k in normal])
    text = (tmp_path / "t" / "tolerance.md").read_text()
    assert f"- Target error: {DEFAULT_GRID[target] * 1000:g} mm" in text
    assert "trials used (bisection and one-point probes): " in text and "- this run: executions: " in text


def test_report_counts_failures_by_location(demo, tmp_path):
    report = run_tolerance(demo, tmp_path / "t", conditions=("normal",), trials=6, trial_function=threshold_trial)
    expected: dict = {}
    for unit in report.units:
        k = known_tolerance_index("normal", unit.seed, unit.direction)
        for index, ok in unit.bisection.probes:
            if ok:
                continue
            beyond = DEFAULT_GRID[index] - 0.005 * k
            location = ("safety stop in G_l S_r (left arm)" if beyond > 0.02 + 1e-9 else
                        "support lost in S_l G_r" if beyond > 0.01 + 1e-9 else "plan done: c2 never inserted")
            bucket = expected.setdefault(("normal", unit.direction), {})
            bucket[location] = bucket.get(location, 0) + 1
    assert report.failures() == expected
    text = (tmp_path / "t" / "tolerance.md").read_text()
    for (label, direction), counts in expected.items():
        for location, count in counts.items():
            assert f"| {label} | {direction} | {location} | {count} |" in text
    # A one-point run's failures count too (its units have no bisection probe).
    run_tolerance(demo, tmp_path / "t", conditions=("zero",), trials=6, trial_function=threshold_trial, grid=(0.06,))
    for seed in range(6):
        for direction in DIRECTIONS:
            beyond = 0.06 - 0.005 * known_tolerance_index("zero", seed, direction)
            if beyond > 1e-9:
                location = ("safety stop in G_l S_r (left arm)" if beyond > 0.02 + 1e-9 else
                            "support lost in S_l G_r" if beyond > 0.01 + 1e-9 else "plan done: c2 never inserted")
                bucket = expected.setdefault(("zero", direction), {})
                bucket[location] = bucket.get(location, 0) + 1
    assert any(label == "zero" for label, _ in expected)
    assert read_tolerance_report(tmp_path / "t").failures() == expected


def test_variants_are_compared_with_normal_on_the_same_set_up(demo, tmp_path):
    out = tmp_path / "t"
    run_tolerance(demo, out, conditions=("normal", "high"), trials=4, trial_function=threshold_trial)
    report = run_tolerance(demo, out, conditions=("high",), trials=4, options=TrialOptions(control=ControlOptions(grasp_retries=2, grasp_contact_force=20.0)), trial_function=threshold_trial)
    labels = [v.label for v in report.variants]
    assert labels == ["normal", "high", "high (retries 2, contact 20 N)"]
    compliant = report.variants[2]
    assert compliant.reference == report.variants[0]
    assert report.wilcoxon(compliant, "x+").pairs == 4
    oracle = TrialOptions(run=RunOptions(perception="oracle"))
    assert Variant(condition="zero", options=oracle).reference == Variant(condition="normal", options=oracle)
    banded = run_tolerance(demo, out, conditions=("normal",), trials=4, options=TrialOptions(control=ControlOptions(internal_force_band=(-10, 10))), trial_function=threshold_trial)
    variant = [v for v in banded.variants if v.options.control.internal_force_band is not None]
    assert [v.label for v in variant] == ["normal (band -10, 10 N)"]
    assert variant[0].reference == report.variants[0]  # compared with the paper's normal


# --- files and the command line -------------------------------------------------------------------

def test_cli_tolerance_and_the_report_from_the_lines_alone(demo, tmp_path, capsys, monkeypatch):
    from dlomimic import cli

    out = tmp_path / "cli"
    drawn = spy_on_figures(monkeypatch)
    assert cli.main(["experiment", "tolerance", "--demo", str(demo), "--conditions", "normal,replay", "--trials", "3",
                     "--grid", "0,0.02,0.04,0.06,0.08", "--out", str(out), "--no-progress",
                     "--trial-function", "experiment_trial_double:threshold_trial"]) == 0
    printed = capsys.readouterr().out
    assert "wrote " + str(out / "tolerance.md") in printed
    for name in ("tolerance.md", "tolerance.csv", "tolerance_curves.csv", "tolerance.png"):
        assert (out / name).exists(), name
    # The figure: per direction, per variant the fraction of the 3 seeds whose known tolerance
    # reaches each grid error, in its own line style, with its Wilson band.
    (figure,) = drawn["plot_tolerance"]
    assert_written(figure, out / "tolerance.png", dpi=120)
    grid = [0.0, 0.02, 0.04, 0.06, 0.08]
    assert len(figure.axes) == len(DIRECTIONS)
    for axis, direction in zip(figure.axes, DIRECTIONS):
        assert [line.get_label() for line in axis.get_lines()] == ["normal (n = 3)", "replay (n = 3)"]
        assert [line.get_linestyle() for line in axis.get_lines()] == ["-", "--"]
        assert len(axis.collections) == 2  # one band per curve
        for line, condition in zip(axis.get_lines(), ("normal", "replay")):
            np.testing.assert_allclose(line.get_xdata(), [r * 1000 for r in grid], rtol=1e-15)
            reaches = [[r <= known_tolerance_index(condition, seed, direction) * TOLERANCE_STEP + 1e-9
                        for seed in range(3)] for r in grid]
            np.testing.assert_allclose(line.get_ydata(), [np.mean(r) for r in reaches], atol=1e-15)
        assert axis.get_title() == f"{direction}: units with tolerance >= r (95% Wilson)"
    assert figure.axes[0].get_ylabel() == "fraction inserting both constraints"
    csv_before = (out / "tolerance.csv").read_text()
    curves_before = (out / "tolerance_curves.csv").read_text()
    for name in ("tolerance.md", "tolerance.csv", "tolerance_curves.csv", "tolerance.png"):
        (out / name).unlink()
    assert cli.main(["experiment", "tolerance-report", "--out", str(out), "--grid", "0,0.02,0.04,0.06,0.08"]) == 0
    assert (out / "tolerance.csv").read_text() == csv_before
    assert (out / "tolerance_curves.csv").read_text() == curves_before
    assert "## The target" in (out / "tolerance.md").read_text()
    redrawn = drawn["plot_tolerance"][1]  # from the lines alone: the same curves
    assert_written(redrawn, out / "tolerance.png", dpi=120)
    for before, after in zip(figure.axes, redrawn.axes):
        assert [line.get_label() for line in after.get_lines()] == [line.get_label() for line in before.get_lines()]
        for old, new in zip(before.get_lines(), after.get_lines()):
            np.testing.assert_array_equal(new.get_ydata(), old.get_ydata())
    capsys.readouterr()
    assert cli.main(["experiment", "tolerance", "--demo", str(demo), "--grid", "0.04,0.02"]) == 2
    assert "the grid must be strictly increasing; got [0.04, 0.02]" in capsys.readouterr().err
    assert cli.main(["experiment", "tolerance-report", "--out", str(tmp_path / "nowhere")]) == 2
    assert "no trial lines at" in capsys.readouterr().err


def test_grid_parsing():
    assert parse_grid("0:0.08:0.005") == DEFAULT_GRID
    assert parse_grid("0, 0.04,0.08") == (0.0, 0.04, 0.08)
    assert parse_grid("0.035:0.035:0.005") == (0.035,)
    assert parse_grid("0:0.08:0.005")[7] == float("0.035")  # the key of robustness's --magnitudes 0.035
    with pytest.raises(dlomimic.ParameterError, match=r"expected comma-separated errors \[m\] or START:STOP:STEP"):
        parse_grid("0:0.08")
    with pytest.raises(dlomimic.ParameterError, match=r"finite errors >= 0 m; got \[-0.01\]"):
        parse_grid("-0.01")
    with pytest.raises(dlomimic.ParameterError, match=r"START, STOP must be finite and STEP > 0"):
        parse_grid("0:0.08:0")




def test_the_progress_bar_counts_the_probes(demo, tmp_path, capsys):
    """The runner reports its probes (on_trial); the command line's bar draws them, the library nothing."""
    from dlomimic.cli.progress import TrialBar

    reports = []
    report = run_tolerance(demo, tmp_path / "t", conditions=("normal",), trials=3, trial_function=threshold_trial,
                           on_trial=lambda done, total, record: reports.append((done, total, record is not None)))
    probes = sum(len(u.bisection.probes) for u in report.units)
    assert capsys.readouterr().err == ""
    assert reports[0] == (0, 3 * 2 * 5, False) and reports[-1] == (probes, probes, False)  # the rounds
    assert [done for done, _, finished in reports if finished] == list(range(1, probes + 1))  # each probe
    # Resumed, every probe comes from the cache: the bar starts full.
    with TrialBar("tolerance", unit="probe") as bar:
        run_tolerance(demo, tmp_path / "t", conditions=("normal",), trials=3, trial_function=threshold_trial,
                      on_trial=bar)
    err = capsys.readouterr().err
    assert f"{probes}/{probes}" in err and "probe" in err


def test_the_target_is_not_claimed_while_the_replay_units_are_unfinished(demo, tmp_path):
    """A study killed in its first round has no finished replay unit: the report says the target
    error is not determined (not that the replay inserts everywhere); with some units finished it
    says how many are not."""
    from dlomimic.experiments.tolerance_files import format_tolerance

    killed = Counting(fail_after=4)  # 2 conditions x 3 seeds x 2 signs = 12 units: the first round is cut
    with pytest.raises(ExperimentError, match="killed"):
        run_tolerance(demo, tmp_path / "t", conditions=("normal", "replay"), trials=3, trial_function=killed)
    text = format_tolerance(read_tolerance_report(tmp_path / "t"))
    assert "replay has no finished unit yet (" in text and "the target error is not determined" in text
    assert "more than half of its" not in text

    # A 3-point grid takes exactly 2 probes per unit, so no unit finishes in round 1 (6 probes: 3
    # seeds x 2 signs) and each probe of round 2 finishes one: killed after 8 probes, 2 units of 6
    # are finished.
    grid = (0.0, 0.04, 0.08)
    partly = Counting(fail_after=8)
    with pytest.raises(ExperimentError, match="killed"):
        run_tolerance(demo, tmp_path / "r", conditions=("replay",), trials=3, trial_function=partly, grid=grid)
    report = read_tolerance_report(tmp_path / "r", grid=grid)
    summary = report.summary(next(v for v in report.variants if v.condition == "replay"), POOLED)
    assert (summary.units, summary.incomplete) == (2, 4)
    text = format_tolerance(report)
    assert "4 of its units are not finished yet" in text or "Of replay's units, 4 are not finished yet" in text


def _inserts_only_off_zero_towards_the_testbed(spec):
    """A stand-in of the offset layout's normal: x+ inserts for 0 < r <= 20 mm, nothing else does
    (at r = 0 it fails, whatever the sign: the same execution)."""
    r = spec.perturbation_model().base_error
    ok = spec.perturbation_model().direction == "x+" and 1e-9 < r <= 0.02 + 1e-9
    return {"constraint_1": ok, "constraint_2": ok, "success": ok, "status": "done", "reason": "done",
            "time_s": 100.0, "peak_force": 10.0, "peak_force_n": 10.0, "message": "stand-in"}


def test_the_zero_error_trial_of_the_other_sign_checks_monotonicity(demo, tmp_path):
    """x+ and x- at 0 mm are one execution: the x- bisection's failure at 0 mm, with x+ inserting at
    15-20 mm, is reported as a violation of the x+ units' monotonicity, while their bisection (which
    never probes 0 mm) is left as it is."""
    from dlomimic.experiments.tolerance_files import format_tolerance

    report = run_tolerance(demo, tmp_path / "t", conditions=("normal",), trials=2,
                           trial_function=_inserts_only_off_zero_towards_the_testbed)
    plus = [u for u in report.units if u.direction == "x+"]
    minus = [u for u in report.units if u.direction == "x-"]
    assert [u.tolerance_m for u in plus] == [0.02, 0.02] and all(u.below_grid for u in minus)
    assert all(u.zero_twin == [False] for u in plus) and all(u.violations == [(0.0, 0.02)] for u in plus)
    assert all(u.violations == [] for u in minus)
    text = format_tolerance(report)
    assert "seen violated in 2 unit(s)" in text and "normal seed 0 x+: fails at 0 mm, inserts at 20 mm" in text


def _registered_always_inserts(spec):
    """threshold_trial, except that a registered trial inserts at every error."""
    result = threshold_trial(spec)
    if spec.control_options().register_references:
        result = result | {"constraint_1": True, "constraint_2": True, "success": True}
    return result


def test_a_variant_probed_at_the_target_error_alone_counts_there(demo, tmp_path):
    """The target compares every variant at the replay's target error: a variant with one probe per
    unit at that error (`--grid` of one point) has its observed outcomes there, the others what
    their tolerances imply, and McNemar pairs them by seed and sign."""
    out = tmp_path / "t"
    run_tolerance(demo, out, conditions=("normal", "replay"), trials=6, trial_function=threshold_trial)
    (row,) = read_tolerance_report(out).target()
    target = row["error_m"]
    counting = Counting(_registered_always_inserts)
    run_tolerance(demo, out, conditions=("normal", "replay"), trials=6, trial_function=counting, grid=(target,), options=TrialOptions(control=ControlOptions(register_references=True)))
    assert len(counting.keys) == 24  # one probe per condition, seed and sign
    run_tolerance(demo, out, conditions=("high",), trials=2, trial_function=threshold_trial,
                  grid=(0.0,))  # probed elsewhere only: not among the target's conditions
    report = read_tolerance_report(out)
    (row,) = report.target()  # the registered replay is a compared condition, not a second baseline
    entries = {e["label"]: e for e in row["conditions"]}
    assert "high" not in entries
    assert entries["replay (registered)"]["rate"].successes == 12
    registered = entries["normal (registered)"]
    assert (registered["rate"].successes, registered["rate"].trials) == (12, 12) and registered["reaches_90"]
    index = DEFAULT_GRID.index(target)
    normal = [expected_index("normal", s, d) >= index for s in range(6) for d in DIRECTIONS]
    assert registered["mcnemar"] == mcnemar_exact([True] * 12, normal)
    assert entries["normal"]["rate"].successes == sum(normal)
    from dlomimic.experiments.tolerance_files import format_tolerance
    assert "normal (registered)" in format_tolerance(report).split("## The target")[1]


def test_cli_param_overrides_and_the_registration_reach_the_trial_lines(demo, tmp_path):
    from dlomimic import cli

    out = tmp_path / "cli"
    assert cli.main(["experiment", "tolerance", "--demo", str(demo), "--conditions", "normal", "--trials", "1",
                     "--grid", "0.03", "--out", str(out), "--no-progress", "--register-references",
                     "--param", "p_k=x5", "--param", "p_tau=x0.5", "--param", "p_m=7",
                     "--trial-function", "experiment_trial_double:threshold_trial"]) == 0
    specs = [TrialSpec.from_dict(line["spec"]) for line in lines(out / "trials.jsonl")]
    normal = dlomimic.AdmittanceParams.paper("normal")
    assert len(specs) == 2 and {s.perturbation_model().direction for s in specs} == set(DIRECTIONS)
    for spec in specs:
        assert spec.control_options().params == {"p_k": pytest.approx(5 * normal.p_k), "p_m": 7.0}
        assert spec.control_options().time_warp == {"p_tau": pytest.approx(0.5 * dlomimic.TimeWarp().p_tau)}
        assert spec.control_options().register_references is True and spec.perturbation_model().base_error == 0.03
    assert cli.main(["experiment", "tolerance", "--demo", str(demo), "--param", "q=1"]) == 2


def test_one_point_probes_get_their_own_section_against_normal_and_zero(demo, tmp_path):
    """A one-point run (the gain sweep's design) has units without bisection probes: the report
    names the error, and per variant gives the rate there with McNemar against normal and zero on
    the same seeds (observed outcomes where a unit has them, implied ones otherwise)."""
    out = tmp_path / "t"
    run_tolerance(demo, out, conditions=("zero", "normal"), trials=6, trial_function=threshold_trial)
    run_tolerance(demo, out, conditions=("normal",), trials=6, trial_function=_registered_always_inserts, grid=(0.02,), directions=("x-",), options=TrialOptions(control=ControlOptions(params={"p_k": 10.0}, register_references=True)))
    report = read_tolerance_report(out)
    index = DEFAULT_GRID.index(0.02)
    assert report.one_point_errors() == [(index, ("x-",))]
    rows = {row["label"]: row for row in report.at_error(index, ("x-",))}
    swept = rows["normal (p_k=10, registered)"]
    assert (swept["rate"].successes, swept["rate"].trials) == (6, 6)
    for name in ("normal", "zero"):
        theirs = [expected_index(name, s, "x-") >= index for s in range(6)]
        assert swept[name] == mcnemar_exact([True] * 6, theirs)
        assert rows[name]["rate"].successes == sum(theirs)
    assert "zero" not in rows["zero"] and "normal" not in rows["normal"] and "replay" not in swept  # no replay run
    from dlomimic.experiments.tolerance_files import format_tolerance

    text = format_tolerance(report)  # tolerance-report's text on the study's grid
    assert "## At 20 mm (x-): the one-point probes" in text and "| normal (p_k=10, registered) | 6/6 = 100%" in text
    tolerances = text.split("## Tolerances")[1].split("## Paired")[0]
    assert "| normal | x- | 6 |" in tolerances and "registered" not in tolerances  # no bisection: no tolerance row
    summary = report.summary(next(v for v in report.variants if v.options.control.register_references), "x-")
    assert (summary.units, summary.incomplete) == (0, 0)


def test_at_zero_error_the_signs_are_one_execution(demo, tmp_path):
    """At 0 mm x+ and x- are the same execution: a unit without its own 0 mm trial takes the other
    sign's (not what its tolerance implies), and a one-point section counts one unit per seed."""
    out = tmp_path / "t"
    run_tolerance(demo, out, conditions=("normal",), trials=4, trial_function=_inserts_only_off_zero_towards_the_testbed)
    run_tolerance(demo, out, conditions=("normal",), trials=4, trial_function=_registered_always_inserts, grid=(0.0,), directions=("x-",), options=TrialOptions(control=ControlOptions(register_references=True)))
    report = read_tolerance_report(out)
    plus = [u for u in report.units if u.variant.condition == "normal" and not u.variant.options.control.register_references
            and u.direction == "x+"]
    assert all(u.tolerance_m == 0.02 and u.outcome_at(0) is False for u in plus)  # implied True, observed False
    assert report.one_point_errors() == [(0, ("x-",))]
    rows = {row["label"]: row for row in report.at_error(0, ("x+", "x-"))}
    assert (rows["normal"]["rate"].successes, rows["normal"]["rate"].trials) == (0, 4)  # one per seed
    assert rows["normal (registered)"]["normal"] == mcnemar_exact([True] * 4, [False] * 4)


def test_one_point_errors_are_units_with_a_single_trial_on_the_grid(demo, tmp_path):
    out = tmp_path / "t"
    run_robustness(demo, out, magnitudes=[0.01, 0.02], conditions=("normal",), trials=2, direction="x+",
                   trial_function=threshold_trial)
    assert read_tolerance_report(out).one_point_errors() == []  # two errors per unit: not a one-point probe
    run_tolerance(demo, out, conditions=("zero",), trials=2, trial_function=threshold_trial,
                  grid=(0.04,), directions=("x+",))
    assert read_tolerance_report(out).one_point_errors() == [(DEFAULT_GRID.index(0.04), ("x+",))]


def test_admittance_overrides_do_not_apply_to_the_replay(demo, tmp_path, capsys):
    from dlomimic import cli

    with pytest.raises(dlomimic.ParameterError, match=r"^admittance / time-warp overrides \(params, time_warp, "
                                                      r"--param\) do not apply to the replay"):
        run_tolerance(demo, tmp_path / "t", conditions=("normal", "replay"), trials=1, trial_function=threshold_trial, options=TrialOptions(control=ControlOptions(params={"p_k": 10.0})))
    for argv, message in ((["--param", "p_k=x5", "--param", "p_k=x20"], "parameter 'p_k' given twice"),
                          (["--param", "p_k"], "--param expects NAME=VALUE (e.g. p_k=x5); got 'p_k'"),
                          (["--param", "q=1"], "unknown parameter 'q'; valid: m, d, k, p_m, p_d, p_k")):
        assert cli.main(["experiment", "tolerance", "--demo", str(demo), "--conditions", "normal", *argv,
                         "--trial-function", "experiment_trial_double:threshold_trial"]) == 2
        assert message in capsys.readouterr().err


def test_a_study_committed_in_parts_reports_as_one(demo, tmp_path, capsys):
    """Trial lines split over several files (each under the repository's size limit) give the
    report of the joined lines; a key in two parts counts once."""
    from dlomimic import cli

    out = tmp_path / "t"
    run_tolerance(demo, out, conditions=("normal", "replay"), trials=3, trial_function=threshold_trial)
    text = (out / "trials.jsonl").read_text().splitlines(keepends=True)
    half = len(text) // 2
    (tmp_path / "a.jsonl").write_text("".join(text[:half + 1]))  # one line in both parts
    (tmp_path / "b.jsonl").write_text("".join(text[half:]))
    whole = read_tolerance_report(out)
    parts = read_tolerance_report([tmp_path / "a.jsonl", tmp_path / "b.jsonl"])
    assert [(u.variant, u.seed, u.direction, u.tolerance_m) for u in parts.units] == \
           [(u.variant, u.seed, u.direction, u.tolerance_m) for u in whole.units]
    assert cli.main(["experiment", "tolerance-report", "--out", str(tmp_path / "r"), "--trials-file",
                     str(tmp_path / "a.jsonl"), "--trials-file", str(tmp_path / "b.jsonl")]) == 0
    assert (tmp_path / "r" / "tolerance.csv").read_text() == (out / "tolerance.csv").read_text()
