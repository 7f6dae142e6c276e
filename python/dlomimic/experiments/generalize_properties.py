"""The scene properties the generalization study varies (`PROPERTIES`) and the sides of their ranges
(`SIDES`): what the study, its files and its figure share."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

__all__ = ["Property", "PROPERTIES", "SIDES", "GAP_CLEARANCE"]

#: The sides of a property's range a bisection walks, from the demonstrated value outwards.
SIDES = ("low", "high")
#: Clearance above the tube's diameter of the tightest wall gap the study tries [m].
GAP_CLEARANCE = 0.001


@dataclass(frozen=True)
class Property:
    """One property of the execution's scene the study varies."""

    field: str  #: the SceneParams field
    low: float | None  #: the range's lower end (a factor if `relative`); None: just above the tube
    high: float  #: its upper end
    relative: bool  #: values are factors of the demonstrated value ("x4"), else absolute
    log: bool  #: the bisection's grid is geometric
    fixed: tuple[float, ...]  #: the fixed points (factors if `relative`)
    unit: str = ""  #: of an absolute value

    def absolute(self, value: float, scene: Mapping[str, Any]) -> float:
        """The field's absolute value at `value` (a factor if relative), to 6 significant digits
        (a key's number)."""
        return float(f"{value * float(scene[self.field]) if self.relative else value:.6g}")

    def bounds(self, scene: Mapping[str, Any]) -> tuple[float, float]:
        """The range's ends as absolute values (the lowest wall gap: the tube's diameter + 1 mm)."""
        if self.low is None:
            low = float(f"{2.0 * float(scene['tube_radius']) + GAP_CLEARANCE:.6g}")
        else:
            low = self.absolute(self.low, scene)
        return low, self.absolute(self.high, scene)

    def side_grid(self, scene: Mapping[str, Any], side: str, points: int) -> tuple[float, ...]:
        """The demonstrated value (index 0), then `points` values out to the side's end."""
        nominal = float(scene[self.field])
        end = self.bounds(scene)[0 if side == "low" else 1]
        if self.log:
            values = [nominal * (end / nominal) ** (i / points) for i in range(1, points + 1)]
        else:
            values = [nominal + (end - nominal) * i / points for i in range(1, points + 1)]
        return (nominal,) + tuple(float(f"{v:.6g}") for v in values)

    def label(self, absolute: float, scene: Mapping[str, Any]) -> str:
        """"x4" (a factor of the demonstrated value) for a relative property, "0.045 m" for an absolute one."""
        if self.relative:
            return f"x{absolute / float(scene[self.field]):.3g}"
        return f"{absolute:g}{' ' + self.unit if self.unit else ''}"


PROPERTIES = {p.field: p for p in (
    Property("tube_bending_stiffness", 0.05, 20.0, relative=True, log=True, fixed=(0.1, 0.25, 4.0, 10.0)),
    Property("tube_mass", 0.25, 4.0, relative=True, log=True, fixed=(0.5, 2.0)),
    Property("tube_friction", 0.2, 1.5, relative=False, log=False, fixed=(0.4, 1.2)),
    Property("wall_gap", None, 0.08, relative=False, log=False, fixed=(0.045, 0.06), unit="m"),
)}
