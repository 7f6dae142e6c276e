"""Generalization study: how far one demonstration's plan carries when the tube and the clips of the
execution are not the demonstrated ones (docs/experiments.md, "Generalization study").

The demonstration stays the nominal one; each execution changes one field of its scene
(`dlomimic.simulation.scene.execution_scene`, a trial's `scene`: field -> absolute value, in the key only when
set). Four properties (`PROPERTIES`): the tube's bending stiffness and mass (factors of the
demonstrated value, on a log scale), its friction and the clips' wall gap (absolute values).

Two parts, on the paired units of the paper's set-up (seeds first_seed.., the base error of
Sec. IV-B: 1 cm, box):

- **fixed points** (`Property.fixed`, and the demonstrated scene itself): every variant (`VARIANTS`:
  the replay, zero, normal, the robustness study's best, normal registered with p_tau x2, and
  that best with the method's fixes: the settle phase, and the settle phase with the height
  carry) on every unit;
- **bisection**: per property, side ("low": from the demonstrated value down to the range's lower
  end, "high": up to its upper end) and unit, the last grid value that still inserts both
  constraints. The side's grid has the demonstrated value at index 0 (its trial is the plain one,
  no scene key: Table II's line of that seed) and `points` values out to the range's end
  (geometric for a log property). It assumes success is monotone along a side for a unit (as the
  tolerance study does for the base error, `dlomimic.experiments.bisection.Bisection`, reused
  here); the fixed points check it where they fall on a side (`GeneralizeReport.violations`).

Rounds submit the next missing trial of every unit at once and store each result as it comes (the
cache, `trials.jsonl`), so a killed run resumes from its lines; the report reads trial lines only
(`generalize_report`), so `experiment generalize-report` redraws the files with no execution.
"""
from __future__ import annotations

import json
import logging
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .._core import ParameterError
from .bisection import Bisection
from .cache import TrialCache
from .executors import TrialProgress, run_trials
from .failures import failure_location, step_names, succeeded
from .generalize_properties import PROPERTIES, SIDES, Property
from .stats import RateSummary, mcnemar_exact
from ..execution.options import ControlOptions, RunOptions
from .trials import TrialFunction, TrialOptions, TrialSpec, demo_digest, run_execution_trial

__all__ = ["Property", "PROPERTIES", "VARIANTS", "BASE_OF", "BISECT_VARIANTS", "SIDES", "variant_spec", "setting_spec",
           "study_specs", "bisection_spec", "run_generalize", "GeneralizeReport", "generalize_report"]

log = logging.getLogger(__name__)

#: The vision's axis estimate of the study's executions unless given (RunOptions' default).
DEFAULT_AXIS = RunOptions().vision_axis


#: What the study compares: each variant's condition and ControlOptions fields. "best" is the
#: robustness study's best variant (docs/results.md): normal with the reference registration and
#: p_tau x2 (20 1/m); "settled" is best with the settle phase of every Manipulate (the fix for the
#: insertion that stops short where the tube needs more force than demonstrated, docs/control.md)
#: and "settled_height" that with the height carry as well (the fix for the re-grasp of a tube
#: that stands higher than the demonstrated one, docs/execution.md): the method's fixes of the
#: study's failures (docs/results.md).
VARIANTS = {
    "replay": ("replay", {}),
    "zero": ("zero", {}),
    "normal": ("normal", {}),
    "best": ("normal", {"register_references": True, "time_warp": {"p_tau": 20.0}}),
    "settled": ("normal", {"register_references": True, "time_warp": {"p_tau": 20.0}, "settle": True}),
    "settled_height": ("normal", {"register_references": True, "time_warp": {"p_tau": 20.0}, "settle": True,
                                  "carry": "height"}),
}


#: A variant built on another by adding fixes to it, by the one it builds on: the report compares
#: the two on their paired units (McNemar), besides each variant against the replay. Both fixes
#: against best: settled isolates the settle phase, settled_height the two fixes together.
BASE_OF = {"settled": "best", "settled_height": "best"}


#: Whose range the bisection measures by default: the best variant, the only one that inserts
#: every unit of the demonstrated scene (10/10 on seeds 0-9; normal 5/10), so that each unit's
#: bisection starts inside the range and finds its end (a unit failing at the demonstrated value
#: has no range to bisect).
BISECT_VARIANTS = ("best",)


def _check_names(names: Sequence[str], known: Mapping, what: str) -> tuple[str, ...]:
    names = tuple(names)
    unknown = [n for n in names if n not in known]
    if not names or unknown or len(set(names)) != len(names):
        raise ParameterError(f"{what} must be distinct names among {', '.join(known)}; got {list(names)}")
    return names


def variant_spec(demo: str | Path, demo_sha256: str, variant: str, seed: int, overrides: Mapping[str, float],
                 vision_axis: str = DEFAULT_AXIS) -> TrialSpec:
    """The trial of `variant` on `seed` with the scene `overrides` (field -> absolute value), at the
    paper's base error, the vision with `vision_axis` (RunOptions.vision_axis)."""
    condition, control = VARIANTS[variant]
    return setting_spec(demo, demo_sha256, condition, control, seed, overrides, vision_axis)


def setting_spec(demo: str | Path, demo_sha256: str, condition: str, control: Mapping[str, Any], seed: int,
                 overrides: Mapping[str, float], vision_axis: str = DEFAULT_AXIS) -> TrialSpec:
    """The trial of `condition` with the ControlOptions fields `control` (a variant's, or any
    setting's, e.g. tuned gains) on `seed` with the scene `overrides`, at the paper's base error."""
    return TrialSpec(demo=str(demo), condition=condition, seed=seed, demo_sha256=demo_sha256,
                     options=TrialOptions(control=ControlOptions(**control), run=RunOptions(vision_axis=vision_axis),
                                          scene=dict(overrides)))


def study_specs(demo: str | Path, scene: Mapping[str, Any], *, properties: Sequence[str], variants: Sequence[str],
                seeds: Sequence[int], demo_sha256: str, vision_axis: str = DEFAULT_AXIS) -> list[TrialSpec]:
    """The fixed points' trials, unit-major (the demonstrated scene, then every point, with every
    variant, of seed 0 first), so that an interrupted run has paired data for what it finished.
    The demonstrated scene's trial is the plain one (no scene key: Table II's line of the seed, and
    a bisection's index 0)."""
    points = [{}] + [{name: PROPERTIES[name].absolute(value, scene)}
                     for name in properties for value in PROPERTIES[name].fixed]
    return [variant_spec(demo, demo_sha256, variant, seed, overrides, vision_axis)
            for seed in seeds for overrides in points for variant in variants]


def bisection_spec(demo: str | Path, demo_sha256: str, variant: str, seed: int, name: str,
                   value: float, scene: Mapping[str, Any], vision_axis: str = DEFAULT_AXIS) -> TrialSpec:
    """A bisection's trial: the demonstrated value is the plain trial (no scene key)."""
    return variant_spec(demo, demo_sha256, variant, seed, {} if value == float(scene[name]) else {name: value},
                        vision_axis)


def run_generalize(demo: str | Path, out: str | Path, *, properties: Sequence[str] = tuple(PROPERTIES),
                   variants: Sequence[str] = tuple(VARIANTS), trials: int = 10, first_seed: int = 0,
                   bisect_variants: Sequence[str] = BISECT_VARIANTS, bisect_trials: int = 5, points: int = 6,
                   parts: Sequence[str] = ("fixed", "bisection"), workers: int = 1, scheduler: str | None = None,
                   trial_function: TrialFunction = run_execution_trial, on_trial: TrialProgress | None = None,
                   demo_sha256: str | None = None, vision_axis: str = DEFAULT_AXIS) -> "GeneralizeReport":
    """Run (or resume) the study and write its files in `out` (`GeneralizeReport.write`); returns
    the report over every trial line in `out`/trials.jsonl. `trials` units per fixed point,
    `bisect_trials` per bisection (seeds first_seed..), `points` grid values per side.
    `on_trial(done, total, record)`: the progress of each part's trials, as `run_trials` reports it."""
    from ..recording.demonstration import Demonstration

    properties = _check_names(properties, PROPERTIES, "properties")
    variants = _check_names(variants, VARIANTS, "variants")
    bisect_variants = _check_names(bisect_variants, VARIANTS, "bisect_variants")
    parts = _check_names(parts, {"fixed": 0, "bisection": 0}, "parts")
    for name, value, least in (("trials", trials, 1), ("bisect_trials", bisect_trials, 1), ("points", points, 1),
                               ("first_seed", first_seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ParameterError(f"{name} must be an int >= {least}; got {value!r}")
    scene = Demonstration.load(demo).scene
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    cache = TrialCache(Path(out) / "trials.jsonl")
    if "fixed" in parts:
        specs = study_specs(demo, scene, properties=properties, variants=variants,
                            seeds=range(first_seed, first_seed + trials), demo_sha256=sha, vision_axis=vision_axis)
        log.info("fixed points: %d trials, %d in the cache", len(specs), sum(s.key in cache for s in specs))
        run_trials(specs, trial_function, cache=cache, workers=workers, scheduler=scheduler, on_trial=on_trial)
    if "bisection" in parts:
        units = [(variant, seed, name, side) for seed in range(first_seed, first_seed + bisect_trials)
                 for name in properties for side in SIDES for variant in bisect_variants]
        grids = {(name, side): PROPERTIES[name].side_grid(scene, side, points) for name in properties for side in SIDES}
        bisections = {unit: Bisection(points + 1) for unit in units}
        while True:
            pending: dict[str, TrialSpec] = {}
            for (variant, seed, name, side), bisection in bisections.items():
                while (index := bisection.next_index()) is not None:
                    spec = bisection_spec(demo, sha, variant, seed, name, grids[name, side][index], scene, vision_axis)
                    record = cache.get(spec.key)
                    if record is None:
                        pending.setdefault(spec.key, spec)
                        break
                    bisection.record(index, succeeded(record["result"]))
            if not pending:
                break
            log.info("bisection round: %d trials", len(pending))
            run_trials(list(pending.values()), trial_function, cache=cache, workers=workers, scheduler=scheduler,
                       on_trial=on_trial)
    report = generalize_report(cache.records.values(), scene, demo_sha256=sha, properties=properties,
                               variants=variants, bisect_variants=bisect_variants, points=points,
                               vision_axis=vision_axis)
    report.write(out)
    return report


@dataclass(frozen=True)
class PointRow:
    """One variant at one fixed point."""

    field: str
    value: float  #: absolute
    label: str  #: "x4", "0.045 m"
    variant: str
    rate: RateSummary
    seeds: tuple[int, ...]
    failures: tuple[tuple[str, int], ...]  #: (label, count), most frequent first
    mcnemar: tuple[int, int, float] | None  #: against the replay on the paired seeds: (b, c, p)


@dataclass(frozen=True)
class SideLimit:
    """A bisection's finding for one unit: the last grid value that inserted (None: not even the
    demonstrated one), the first that failed (None: the whole side inserted)."""

    field: str
    side: str
    variant: str
    seed: int
    last_success: float | None
    first_failure: float | None


@dataclass(frozen=True)
class Comparison:
    """A variant against the one it builds on (`BASE_OF`) at one point, on their paired units."""

    field: str | None  #: None: the demonstrated scene
    label: str
    variant: str
    base: str
    units: int
    successes: int  #: the variant's, on the paired units
    base_successes: int
    mcnemar: tuple[int, int, float]  #: (b: only the variant inserts, c: only the base, p)


class GeneralizeReport:
    """Everything the study's files show, from trial lines only."""

    def __init__(self, scene, rows, limits, nominal, violations, info, comparisons=()):
        self.scene = scene
        self.comparisons: list[Comparison] = list(comparisons)
        self.rows: list[PointRow] = rows
        self.limits: list[SideLimit] = limits
        self.nominal: dict[str, RateSummary] = nominal  #: variant -> the demonstrated scene's rate
        self.violations: list[str] = violations
        self.info: dict = info

    def write(self, out: str | Path) -> None:
        """generalize.md, generalize.csv (the fixed points) and generalize.png in `out`."""
        from .generalize_files import write_files

        write_files(self, out)


def _variant_identities(vision_axis: str) -> dict[str, dict]:
    """{variant: the key fields that tell its trials apart} with `vision_axis` (seed, demonstration
    and scene aside): what `generalize_report` matches each trial key against."""
    return {name: _unit_free(json.loads(variant_spec("", "", name, 0, {}, vision_axis).key)) for name in VARIANTS}


def _unit_free(fields: Mapping[str, Any]) -> dict:
    return {k: v for k, v in fields.items() if k not in ("seed", "demo_sha256", "scene")}


def generalize_report(records: Iterable[Mapping[str, Any]], scene: Mapping[str, Any], *, demo_sha256: str,
                      properties: Sequence[str] = tuple(PROPERTIES), variants: Sequence[str] = tuple(VARIANTS),
                      bisect_variants: Sequence[str] = BISECT_VARIANTS, points: int = 6,
                      vision_axis: str = DEFAULT_AXIS) -> GeneralizeReport:
    """The report of the trial lines `records` (a study's trials.jsonl) of the demonstration
    `demo_sha256` whose scene is `scene`."""
    identities = _variant_identities(vision_axis)  # once: a spec key per variant, not per line
    outcomes: dict[tuple[str, str, float | None, int], Mapping[str, Any]] = {}  # (variant, field, value, seed)
    results = []
    for record in records:
        key = json.loads(record["key"])
        if key.get("demo_sha256") != demo_sha256 or key.get("base_error") is not None:
            continue
        variant = next((name for name, fields in identities.items() if fields == _unit_free(key)), None)
        overrides = key.get("scene", {})
        if variant is None or len(overrides) > 1:
            continue
        (field, value), = overrides.items() if overrides else ((None, None),)
        outcomes[(variant, field, value, int(key["seed"]))] = record["result"]
        results.append(record["result"])
    names = step_names(results)
    by_point: dict[tuple[str, str | None, float | None], dict[int, Mapping[str, Any]]] = {}  # -> {seed: result}
    for (variant, field, value, seed), result in outcomes.items():
        by_point.setdefault((variant, field, value), {})[seed] = result

    def successes(variant: str, field: str | None, value: float | None) -> dict[int, bool]:
        return {s: succeeded(r) for s, r in by_point.get((variant, field, value), {}).items()}

    rows = []
    for name in properties:
        prop = PROPERTIES[name]
        for value in prop.fixed:
            absolute = prop.absolute(value, scene)
            replay = successes("replay", name, absolute)
            for variant in variants:
                got = by_point.get((variant, name, absolute))
                if not got:
                    continue
                seeds = tuple(sorted(got))
                failures = Counter(failure_location(got[s], names) for s in seeds if not succeeded(got[s]))
                test = None if variant == "replay" else _paired_mcnemar(successes(variant, name, absolute), replay)
                rows.append(PointRow(name, absolute, prop.label(absolute, scene), variant,
                                     RateSummary.of([succeeded(got[s]) for s in seeds]), seeds,
                                     tuple(failures.most_common()), test))
    compared = [(None, None, "the demonstrated scene")]  # the comparisons' points
    for name in properties:
        for value in PROPERTIES[name].fixed:
            absolute = PROPERTIES[name].absolute(value, scene)
            compared.append((name, absolute, f"{name} {PROPERTIES[name].label(absolute, scene)}"))
    comparisons = []
    for variant, base in BASE_OF.items():
        if variant not in variants or base not in variants:
            continue
        for name, value, label in compared:
            mine, theirs = successes(variant, name, value), successes(base, name, value)
            paired = sorted(set(mine) & set(theirs))
            if paired:
                comparisons.append(Comparison(name, label, variant, base, len(paired), sum(mine[s] for s in paired),
                                              sum(theirs[s] for s in paired), _paired_mcnemar(mine, theirs)))
    nominal = {}
    for variant in variants:
        got = [succeeded(r) for (v, f, _, _), r in outcomes.items() if v == variant and f is None]
        if got:
            nominal[variant] = RateSummary.of(got)
    limits, violations = [], []
    for name in properties:
        for side in SIDES:
            grid = PROPERTIES[name].side_grid(scene, side, points)
            for variant in bisect_variants:
                seeds = sorted({s for (v, f, x, s) in outcomes if v == variant and (f == name or f is None)})
                for seed in seeds:
                    def at(index):
                        value = grid[index]
                        return outcomes.get((variant, None, None, seed) if index == 0 else (variant, name, value, seed))
                    bisection = Bisection(len(grid))
                    while (index := bisection.next_index()) is not None and at(index) is not None:
                        bisection.record(index, succeeded(at(index)))
                    if bisection.next_index() is not None or not any(f == name for (v, f, _, s) in outcomes
                                                                     if v == variant and s == seed):
                        continue  # unfinished, or no bisection of this property for the seed
                    limits.append(SideLimit(name, side, variant, seed,
                                            grid[bisection.lo] if bisection.lo >= 0 else None,
                                            grid[bisection.hi] if bisection.hi < len(grid) else None))
                    violations += _violations(outcomes, variant, seed, name, side, grid, bisection, scene)
    info = {"demo_sha256": demo_sha256, "points per side": points, "vision axis": vision_axis}
    return GeneralizeReport(dict(scene), rows, limits, nominal, violations, info, comparisons)


def _paired_mcnemar(a: Mapping[int, bool], b: Mapping[int, bool]) -> tuple[int, int, float] | None:
    """The exact McNemar test of a against b ({seed: success}) on the seeds both have; None without any."""
    paired = sorted(set(a) & set(b))
    return mcnemar_exact([a[s] for s in paired], [b[s] for s in paired]) if paired else None


def _violations(outcomes, variant, seed, name, side, grid, bisection, scene) -> list[str]:
    """Trials of the unit off the bisection's path that contradict its finding (monotonicity)."""
    nominal = float(scene[name])
    found = []
    for (v, f, value, s), result in outcomes.items():
        if (v, f, s) != (variant, name, seed) or value in grid or (value < nominal) != (side == "low"):
            continue
        def distance(x: float) -> float:  # from the demonstrated value, on the grid's scale
            return abs(math.log(x / nominal)) if PROPERTIES[name].log else abs(x - nominal)

        inside = bisection.lo >= 0 and distance(value) <= distance(grid[bisection.lo])
        outside = bisection.hi < len(grid) and distance(value) >= distance(grid[bisection.hi])
        if (inside and not succeeded(result)) or (outside and succeeded(result)):
            found.append(f"{variant} seed {seed}: {name} = {value:g} {'fails' if inside else 'inserts'} although the "
                         f"bisection found the {side} side's limit between "
                         f"{grid[bisection.lo] if bisection.lo >= 0 else 'none'} and "
                         f"{grid[bisection.hi] if bisection.hi < len(grid) else 'none'}")
    return found
