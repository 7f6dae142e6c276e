"""The tolerance study's units, each (variant, seed, direction) with every trial of that variant
and seed in that direction: `Variant` (a condition with its execution options), `UnitResult` (a
unit's tolerance from its trials), `replay_unit` (a unit's bisection replayed on its trials),
`units_of` (every unit that trial records hold) and the directions (`DEFAULT_DIRECTIONS`, the signs
a study runs unless told).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Mapping, Sequence

from .._core import ParameterError
from .bisection import GRID_MATCH, Bisection, _grid_index
from .failures import succeeded
from ..execution.options import ControlOptions
from ..execution.perturbation import PerturbationModel
from .trials import ERROR_DIRECTIONS, TABLE2_CONDITIONS, TrialOptions, TrialSpec

__all__ = ["DEFAULT_DIRECTIONS", "Variant", "UnitResult", "replay_unit", "units_of"]

#: Across the walls, the signs apart by design: towards (+) and away from (-) the testbed.
DEFAULT_DIRECTIONS = ("x+", "x-")


@dataclass(frozen=True)
class Variant:
    """A condition with its execution options: what a study compares (the seed, the error and its
    direction aside: the options' base error is the paper's)."""

    condition: str
    demo_sha256: str = ""
    options: TrialOptions = TrialOptions()

    @classmethod
    def of(cls, spec: TrialSpec) -> "Variant":
        perturbation = replace(spec.options.perturbation, base_error=PerturbationModel.base_error,
                               direction=PerturbationModel.direction)
        return cls(condition=spec.condition, demo_sha256=spec.demo_sha256,
                   options=replace(spec.options, perturbation=perturbation))

    @property
    def label(self) -> str:
        """"normal", "normal (retries 2, contact 20 N, tank)", ... (the set-up options last)."""
        identity = self.options.shown()
        extra = [f"{k}={v:g}" for k, v in {**identity.pop("params"), **identity.pop("time_warp")}.items()]
        identity.pop("base_error")
        spelled = {"register_references": lambda v: "registered", "grasp_retries": lambda v: f"retries {v}",
                   "grasp_contact_force": lambda v: f"contact {v:g} N",
                   "internal_force_band": lambda v: f"band {v[0]:g}, {v[1]:g} N", "passivity": str,
                   "carry": lambda v: f"{v} carry", "perception": str}
        extra += [spell(identity.pop(name)) for name, spell in spelled.items() if name in identity]
        extra += [f"{name} {value}" for name, value in identity.items()]
        return self.condition + (f" ({', '.join(extra)})" if extra else "")

    @property
    def reference(self) -> "Variant":
        """What this variant is compared with: "normal" on the same set-up (demonstration, error
        model, perception, scene, carry) with the paper's phases and gains (no retries, no
        force-limited grasp, no tank, no overrides)."""
        return Variant(condition="normal", demo_sha256=self.demo_sha256,
                       options=replace(self.options, control=ControlOptions(carry=self.options.control.carry)))

    @property
    def setup(self) -> tuple:
        return (self.demo_sha256, self.reference.options)

    @property
    def is_baseline(self) -> bool:
        """The pure position replay of the paper (the target's baseline): replay on its set-up with
        nothing of this project's (a registered replay is one of the compared conditions)."""
        return self == replace(self.reference, condition="replay")


@dataclass
class UnitResult:
    """The tolerance of one (variant, seed, direction) from its trials."""

    variant: Variant
    seed: int
    direction: str
    grid: tuple
    bisection: Bisection
    #: every trial of the unit in the cache: [(base error [m], success, record)], by error
    observations: list = field(default_factory=list)
    #: outcomes of the same variant and seed at zero error under the other sign (x+ <-> x-): the
    #: very same execution (dx = +0 or -0), kept apart from the unit's own trials and used only to
    #: check the monotonicity assumption from r = 0 on
    zero_twin: list = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.bisection.next_index() is None

    @property
    def tolerance_index(self) -> int | None:
        """Index of the largest grid error that inserts (-1: none); None while incomplete."""
        return self.bisection.lo if self.complete else None

    @property
    def tolerance_m(self) -> float | None:
        """The tolerance [m]; a unit failing at every grid error counts one first step below
        the grid (grid[0] - (grid[1] - grid[0]), or grid[0] - 0.005 for a one-point grid), one
        inserting at every error counts as the grid's last value (censored: >= it)."""
        index = self.tolerance_index
        if index is None:
            return None
        if index >= 0:
            return self.grid[index]
        step = self.grid[1] - self.grid[0] if len(self.grid) > 1 else 0.005
        return round(self.grid[0] - step, 9)

    @property
    def below_grid(self) -> bool:
        return self.tolerance_index == -1

    @property
    def above_grid(self) -> bool:
        return self.tolerance_index == len(self.grid) - 1

    @property
    def first_failure(self) -> dict | None:
        """The record of the failing probe just above the tolerance (None: none, or incomplete)."""
        index = self.tolerance_index
        if index is None or index + 1 >= len(self.grid):
            return None
        return self._record_at(self.grid[index + 1])

    def _record_at(self, error: float) -> dict | None:
        for r, _, record in self.observations:
            if abs(r - error) <= GRID_MATCH:
                return record
        return None

    def outcome_at(self, index: int) -> bool | None:
        """Whether the unit inserts both constraints at grid[index]: its trial there if it has one
        (a bisection probe, or a direct probe such as `--grid` at the target error), at 0 mm the
        other sign's trial (the same execution), else what its complete bisection implies under
        monotonicity; None if none is known."""
        for r, success, _ in self.observations:
            if abs(r - self.grid[index]) <= GRID_MATCH:
                return success
        if abs(self.grid[index]) <= GRID_MATCH and self.zero_twin:
            return self.zero_twin[0]
        return None if self.tolerance_index is None else self.tolerance_index >= index

    @property
    def probe_records(self) -> list[dict]:
        """The records of the bisection's probes, in the order probed."""
        return [self._record_at(self.grid[i]) for i, _ in self.bisection.probes]

    @property
    def violations(self) -> list[tuple[float, float]]:
        """(failing error, larger inserting error) pairs among the unit's trials [m]: the
        monotonicity assumption seen violated (each failure with the largest success above it)."""
        pairs = []
        outcomes = [(r, ok) for r, ok, _ in self.observations] + [(0.0, ok) for ok in self.zero_twin]
        for r_fail, success in sorted(set(outcomes)):
            if success:
                continue
            above = [r for r, ok in outcomes if ok and r > r_fail + GRID_MATCH]
            if above:
                pairs.append((r_fail, max(above)))
        return pairs


def replay_unit(variant: Variant, seed: int, direction: str, grid: Sequence[float],
                observations: Iterable[tuple[float, bool, dict]]) -> UnitResult:
    """The unit's bisection replayed on its cached outcomes (as far as they go)."""
    observations = sorted(observations, key=lambda o: o[0])
    by_index = {}
    for error, success, _ in observations:
        index = _grid_index(grid, error)
        if index is not None:
            by_index[index] = success
    bisection = Bisection(len(grid))
    while (index := bisection.next_index()) is not None and index in by_index:
        bisection.record(index, by_index[index])
    return UnitResult(variant, seed, direction, tuple(grid), bisection, observations)


def units_of(records: Iterable[Mapping[str, Any]], grid: Sequence[float], directions: Sequence[str],
             demo_sha256: str | None = None) -> list[UnitResult]:
    """Every unit that the trial records hold a trial of at some grid error (directions among
    `directions`, demonstration `demo_sha256` if given), its bisection replayed."""
    grouped: dict[tuple, list] = {}
    for record in records:
        spec = TrialSpec.from_dict(record["spec"])
        model = spec.perturbation_model()
        if model.direction not in directions or (demo_sha256 is not None and spec.demo_sha256 != demo_sha256):
            continue
        key = (Variant.of(spec), spec.seed, model.direction)
        grouped.setdefault(key, []).append((float(model.base_error), succeeded(record["result"]), dict(record)))
    units = [replay_unit(v, s, d, grid, obs) for (v, s, d), obs in grouped.items()
             if any(_grid_index(grid, r) is not None for r, _, _ in obs)]
    twins = {"x+": "x-", "x-": "x+"}
    for unit in units:
        if unit.direction in twins:
            other = grouped.get((unit.variant, unit.seed, twins[unit.direction]), [])
            unit.zero_twin = [ok for r, ok, _ in other if abs(r) <= GRID_MATCH]
    return sorted(units, key=lambda u: (TABLE2_CONDITIONS.index(u.variant.condition), u.variant.label,
                                        directions.index(u.direction), u.seed))


def _check_directions(directions: Sequence[str]) -> tuple[str, ...]:
    directions = tuple(directions)
    if not directions or any(d not in ERROR_DIRECTIONS for d in directions) or len(set(directions)) != len(directions):
        raise ParameterError(f"directions must be distinct values among {', '.join(ERROR_DIRECTIONS)}; got {list(directions)}")
    return directions
