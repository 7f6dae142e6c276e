"""The tolerance study's report, computed from trial lines alone (no execution): `ToleranceReport`
(per variant and direction, or pooled over the directions: the tolerances, their Wilcoxon tests
against normal, the success curves, the target error, the one-point probes, the failure locations,
the provenance), `ToleranceSummary` (one row of tolerances) and `tolerance_report`, the report of
trial records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Mapping, Sequence

from .bisection import DEFAULT_GRID, GRID_MATCH, _grid_index, check_grid
from .failures import failure_location, step_names
from .stats import RateSummary, WilcoxonResult, mcnemar_exact, quartiles, wilcoxon_signed_rank
from .tolerance_units import DEFAULT_DIRECTIONS, UnitResult, Variant, _check_directions, units_of

__all__ = ["POOLED", "ToleranceReport", "tolerance_report"]

#: What the one-point sections test every variant against (on the same set-up).
COMPARED_WITH = ("normal", "zero", "replay")
#: The label of the rows that pool the directions (each (seed, direction) one unit).
POOLED = "pooled"


@dataclass(frozen=True)
class ToleranceSummary:
    """The tolerances of one variant and direction (or POOLED) over its complete units."""

    label: str
    direction: str
    units: int  #: complete units (seeds, or seed x direction when pooled)
    incomplete: int  #: units whose bisection is not finished
    below_grid: int  #: units failing at every grid error
    above_grid: int  #: units inserting at every grid error (tolerance censored at the top)
    q1_m: float  #: first quartile of the tolerances [m] (NaN: no unit)
    median_m: float
    q3_m: float
    probes: int  #: trials the complete units' bisections used


@dataclass
class ToleranceReport:
    """Everything `tolerance.md` / `.csv` / `.png` show, computed from trial lines."""

    grid: tuple
    directions: tuple
    units: list
    run_info: dict = field(default_factory=dict)

    @property
    def variants(self) -> list[Variant]:
        return list(dict.fromkeys(u.variant for u in self.units))

    def complete_units(self, variant: Variant, direction: str) -> list[UnitResult]:
        """The complete units of `variant` in `direction` (POOLED: every direction)."""
        return [u for u in self.units if u.variant == variant and u.complete
                and (direction == POOLED or u.direction == direction)]

    def summary(self, variant: Variant, direction: str) -> ToleranceSummary:
        """The tolerances of the variant's bisections (units with a bisection probe: the
        one-point probes have their own sections)."""
        units = [u for u in self.units if u.variant == variant and (direction == POOLED or u.direction == direction)
                 and u.bisection.probes]
        complete = [u for u in units if u.complete]
        if complete:
            q1, median, q3 = quartiles([u.tolerance_m for u in complete])
        else:
            q1 = median = q3 = math.nan
        return ToleranceSummary(variant.label, direction, len(complete), len(units) - len(complete),
                                sum(u.below_grid for u in complete), sum(u.above_grid for u in complete),
                                q1, median, q3, sum(len(u.bisection.probes) for u in complete))

    def curve(self, variant: Variant, direction: str) -> list[RateSummary | None]:
        """Per grid error r: the fraction of complete units whose tolerance is >= r, with its 95%
        Wilson interval (under monotonicity, the success rate at r); None without units."""
        units = self.complete_units(variant, direction)
        if not units:
            return [None] * len(self.grid)
        return [RateSummary.of([u.tolerance_index >= i for u in units]) for i in range(len(self.grid))]

    def _paired(self, variant: Variant, reference: Variant, direction: str) -> tuple[list, list, list]:
        mine = {(u.seed, u.direction): u for u in self.complete_units(variant, direction)}
        theirs = {(u.seed, u.direction): u for u in self.complete_units(reference, direction)}
        keys = sorted(set(mine) & set(theirs))
        return keys, [mine[k] for k in keys], [theirs[k] for k in keys]

    def wilcoxon(self, variant: Variant, direction: str) -> WilcoxonResult | None:
        """The paired Wilcoxon test of `variant`'s tolerances against its reference's (normal) on
        the units both completed (tolerances in mm); None if it is the reference or has no pairs."""
        reference = variant.reference
        if variant == reference:
            return None
        keys, mine, theirs = self._paired(variant, reference, direction)
        if not keys:
            return None
        return wilcoxon_signed_rank([u.tolerance_m * 1000.0 for u in mine], [u.tolerance_m * 1000.0 for u in theirs])

    def target(self) -> list[dict]:
        """The issue's target, per baseline replay (`Variant.is_baseline`): the smallest grid error
        at which it inserts both constraints in at most half of its units (POOLED directions), and there every
        other variant of the same set-up: its rate, interval, units, whether it reaches 90%, and
        the exact McNemar test against normal's outcomes on the same units. A unit's outcome there
        is its trial at that error where it has one, else what its tolerance implies
        (`UnitResult.outcome_at`), so a variant probed at the target error alone counts too."""
        rows = []
        for replay in [v for v in self.variants if v.is_baseline]:
            curve = self.curve(replay, POOLED)
            index = next((i for i, rate in enumerate(curve) if rate is not None and rate.rate <= 0.5), None)
            row = {"replay": replay.label, "error_m": None if index is None else self.grid[index],
                   "replay_rate": None if index is None else curve[index],
                   "replay_summary": self.summary(replay, POOLED), "conditions": []}
            if index is not None:
                for variant in self.variants:
                    if variant == replay or variant.setup != replay.setup:
                        continue
                    outcomes = self._outcomes_at(variant, index)
                    if not outcomes:  # never run at (or around) the target error, e.g. a sweep elsewhere
                        continue
                    rate = RateSummary.of(list(outcomes.values()))
                    entry = {"label": variant.label, "rate": rate, "reaches_90": rate.rate >= 0.9}
                    if variant != variant.reference:
                        normal = self._outcomes_at(variant.reference, index)
                        keys = sorted(set(outcomes) & set(normal))
                        if keys:
                            entry["mcnemar"] = mcnemar_exact([outcomes[k] for k in keys], [normal[k] for k in keys])
                    row["conditions"].append(entry)
            rows.append(row)
        return rows

    def _outcomes_at(self, variant: Variant, index: int, directions: Sequence[str] | None = None
                     ) -> dict[tuple[int, str], bool]:
        """{(seed, direction): inserts both at grid[index]} over the variant's units where known
        (in `directions`, if given). At 0 mm the signs are one execution: one entry per seed,
        (seed, "0")."""
        zero = abs(self.grid[index]) <= GRID_MATCH
        outcomes: dict[tuple[int, str], bool] = {}
        for u in self.units:
            if u.variant != variant or (directions is not None and u.direction not in directions):
                continue
            outcome = u.outcome_at(index)
            if outcome is not None:
                outcomes.setdefault((u.seed, "0" if zero else u.direction), outcome)
        return outcomes

    def one_point_errors(self) -> list[tuple[int, tuple[str, ...]]]:
        """(grid index, directions) of the errors probed by one-point runs (`--grid` of one error,
        or a robustness run at one magnitude): the incomplete units with exactly one trial on the
        grid, sorted."""
        found: dict[int, set] = {}
        for u in self.units:
            on_grid = [i for i in (_grid_index(self.grid, r) for r, _, _ in u.observations) if i is not None]
            if u.complete or len(on_grid) != 1:
                continue
            found.setdefault(on_grid[0], set()).add(u.direction)
        return [(i, tuple(d for d in self.directions if d in found[i])) for i in sorted(found)]

    def at_error(self, index: int, directions: Sequence[str]) -> list[dict]:
        """Every variant at grid[index] in `directions`: its rate of inserting both (the units'
        trials there, else what their tolerances imply) and the exact McNemar tests against normal,
        zero and the replay baseline of the same set-up on the units both have."""
        rows = []
        for variant in self.variants:
            outcomes = self._outcomes_at(variant, index, directions)
            if not outcomes:
                continue
            row = {"label": variant.label, "rate": RateSummary.of(list(outcomes.values()))}
            for name in COMPARED_WITH:
                other = replace(variant.reference, condition=name)
                if other == variant:
                    continue
                theirs = self._outcomes_at(other, index, directions)
                keys = sorted(set(outcomes) & set(theirs))
                if keys:
                    row[name] = mcnemar_exact([outcomes[k] for k in keys], [theirs[k] for k in keys])
            rows.append(row)
        return rows

    def failures(self) -> dict[tuple[str, str], dict[str, int]]:
        """{(variant label, direction): {location: count}} over the failing probes of the
        bisections (every unit, complete or not) and the trials of the units without a bisection
        probe (the one-point runs; `dlomimic.experiments.failures`)."""
        results = [record["result"] for u in self.units for _, _, record in u.observations]
        names = step_names(results)
        counts: dict[tuple[str, str], dict[str, int]] = {}
        for unit in self.units:
            for record in self._used_records(unit):
                location = failure_location(record["result"], names) if record else None
                if location:
                    bucket = counts.setdefault((unit.variant.label, unit.direction), {})
                    bucket[location] = bucket.get(location, 0) + 1
        return counts

    @staticmethod
    def _used_records(unit: UnitResult) -> list:
        """The trials of a unit that the report uses: its bisection probes, or for a unit without
        one (a one-point probe) its trials."""
        return unit.probe_records if unit.bisection.probes else [r for _, _, r in unit.observations]

    def first_failure_location(self, unit: UnitResult, names: Mapping[int, str]) -> str | None:
        record = unit.first_failure
        return None if record is None else failure_location(record["result"], names)

    def provenance(self) -> dict:
        import datetime
        import os
        import platform

        records = {id(record): record for u in self.units for _, _, record in u.observations}
        used = {id(r): r for u in self.units for r in self._used_records(u) if r is not None}
        wall = sum(float(r.get("wall_s", 0.0)) for r in used.values())
        cpu = [float(r.get("cpu_s", math.nan)) for r in used.values()]
        cpu = [c for c in cpu if math.isfinite(c)]
        finished = sorted(str(r.get("finished")) for r in used.values() if r.get("finished"))
        seeds = sorted({u.seed for u in self.units})
        digests = sorted({u.variant.demo_sha256 for u in self.units})
        info = {
            "grid": f"{', '.join(f'{g * 1000:g}' for g in self.grid)} mm",
            "directions": ", ".join(self.directions),
            "seeds": _ranges(seeds) + " (paired across conditions and directions)",
            "demo_sha256": ", ".join(digests),
            "trials used (bisection and one-point probes)": f"{len(used)} of {len(records)} trial lines of these units",
            "trial wall time (sum over those trials, in their workers)": _duration(wall),
            "trial CPU time (sum)": _duration(sum(cpu)) if cpu else "-",
            "probes finished": f"{finished[0]} .. {finished[-1]}" if finished else "-",
            "report date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus, {platform.platform()}",
        }
        return info | self.run_info


def tolerance_report(records: Iterable[Mapping[str, Any]], grid: Sequence[float] = DEFAULT_GRID,
                     directions: Sequence[str] = DEFAULT_DIRECTIONS, demo_sha256: str | None = None) -> ToleranceReport:
    """The report of every unit the trial records hold (no execution)."""
    grid, directions = check_grid(grid), _check_directions(directions)
    return ToleranceReport(grid, directions, units_of(list(records), grid, directions, demo_sha256))


def _ranges(values: Sequence[int]) -> str:
    """"0..19" or "0..4, 7" for sorted ints."""
    parts, start = [], None
    for index, value in enumerate(values):
        if start is None:
            start = value
        if index + 1 == len(values) or values[index + 1] != value + 1:
            parts.append(f"{start}" if start == value else f"{start}..{value}")
            start = None
    return ", ".join(parts) or "-"


def _duration(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes} min {secs} s" if hours else f"{minutes} min {secs} s"
