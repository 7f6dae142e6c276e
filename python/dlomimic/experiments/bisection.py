"""The grid of base errors and the bisection over its indices: the tolerance study's (`tolerance`),
reused by the generalization study along a property's side (`generalize`).

`Bisection` assumes success is monotone along the grid: a unit succeeds at every index up to some
last one and at none beyond. `lo` is the largest index known to succeed (-1: none), `hi` the
smallest known to fail (the grid's length: none); probe `(lo + hi) // 2` until `hi = lo + 1`. A
grid of n points needs at most `n.bit_length()` = ceil(log2(n + 1)) probes per unit (5 for the
default 17 points, against 17 for the whole grid).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

from .._core import ParameterError

__all__ = ["DEFAULT_GRID", "MAX_GRID_POINTS", "check_grid", "max_probes", "Bisection"]

#: Grid of base errors [m]: 0 to 0.08 m in 5 mm steps.
DEFAULT_GRID = tuple(round(0.005 * i, 4) for i in range(17))
#: Most points a grid may have (a typo in a START:STOP:STEP grid should not allocate millions).
MAX_GRID_POINTS = 1000
#: How close a cached trial's base error must be to a grid value to count as that grid point [m].
GRID_MATCH = 1e-9


def check_grid(grid: Sequence[float]) -> tuple[float, ...]:
    """The grid as a tuple of floats; ParameterError unless it is strictly increasing, >= 0, finite."""
    values = tuple(float(v) for v in grid)
    if not values or any(not math.isfinite(v) or v < 0.0 for v in values):
        raise ParameterError(f"the grid must be a non-empty list of finite errors >= 0 m; got {list(values)}")
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ParameterError(f"the grid must be strictly increasing; got {list(values)}")
    return values


def max_probes(unknown: int) -> int:
    """The most probes the bisection needs to resolve `unknown` grid points: ceil(log2(unknown + 1))."""
    return int(unknown).bit_length()


@dataclass
class Bisection:
    """The bisection of one unit over the indices 0..size-1 of the grid (see the module)."""

    size: int  #: grid points
    lo: int = -1  #: largest index known to insert (-1: none yet)
    hi: int = -1  #: smallest index known to fail (size: none yet); set from size
    probes: list = field(default_factory=list)  #: [(index, success)] in the order probed

    def __post_init__(self) -> None:
        if self.hi < 0:
            self.hi = self.size

    def next_index(self) -> int | None:
        """The next grid index to probe; None when the tolerance is known."""
        return None if self.hi - self.lo <= 1 else (self.lo + self.hi) // 2

    def record(self, index: int, success: bool) -> None:
        if index != self.next_index():
            raise ParameterError(f"Bisection.record: expected the outcome at index {self.next_index()}, got {index}")
        self.probes.append((index, bool(success)))
        if success:
            self.lo = index
        else:
            self.hi = index

    @property
    def remaining(self) -> int:
        """The most probes still needed."""
        return max_probes(self.hi - self.lo - 1)


def _grid_index(grid: Sequence[float], error: float) -> int | None:
    for index, value in enumerate(grid):
        if abs(value - error) <= GRID_MATCH:
            return index
    return None
