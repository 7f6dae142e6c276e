"""Command-line text turned into the library's values; the library itself takes numbers, dicts
and tuples, never this text.

- `parse_set`: `--set field=value` items (values as JSON; a bare word stays a string);
- `parse_grid`: a grid of base errors, "0,0.04,0.08" or "START:STOP:STEP";
- `scaled_value` / `resolve_overrides`: a parameter value "1000" or a scale factor "x0.5" of its
  value in a Table I condition (`dlomimic.experiments.trials.base_value`).

Each raises `dlomimic.ParameterError` naming the text it could not read.
"""
from __future__ import annotations

import json
import math
from typing import Sequence

from .._core import ParameterError

__all__ = ["parse_set", "parse_grid", "scaled_value", "check_parameter_name", "resolve_overrides", "scene_overrides"]


def parse_set(items: Sequence[str]) -> dict:
    """`--set field=value` items as a dict, each value parsed as JSON (a bare word stays a
    string); `dlomimic.simulation.scene.scene_params` checks the values."""
    fields = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise ParameterError(f"--set expects field=value, got '{item}'")
        try:
            fields[key] = json.loads(value)
        except json.JSONDecodeError:
            fields[key] = value
    return fields


def parse_grid(text: str) -> tuple[float, ...]:
    """A grid [m] from "0,0.04,0.08" (the values) or "START:STOP:STEP" (START, START + STEP, ...
    up to STOP inclusive), each value rounded to 6 decimals: the double nearest to the decimal
    number, equal to `float("0.035")` as the robustness study's --magnitudes read it."""
    from ..experiments.bisection import MAX_GRID_POINTS, check_grid

    stripped = text.strip()
    parts = stripped.split(":") if ":" in stripped else [v for v in stripped.split(",") if v.strip()]
    try:
        numbers = [float(v) for v in parts]
    except ValueError:
        numbers = []
    if not numbers or (":" in stripped and len(numbers) != 3):
        raise ParameterError(f"grid {text!r}: expected comma-separated errors [m] or START:STOP:STEP")
    if ":" in stripped:
        start, stop, step = numbers
        if not (step > 0.0 and math.isfinite(step) and math.isfinite(start) and math.isfinite(stop)):
            raise ParameterError(f"grid {text!r}: START, STOP must be finite and STEP > 0")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        if count > MAX_GRID_POINTS:
            raise ParameterError(f"grid {text!r} has {count} points; at most {MAX_GRID_POINTS}")
        numbers = [start + i * step for i in range(count)]
    return check_grid([round(v, 6) for v in numbers])


def scaled_value(name: str, text: str, base: float) -> float:
    """A parameter value: "x0.5" (or "*0.5") scales `base`, anything else is an absolute number."""
    stripped = text.strip()
    try:
        if stripped[:1] in ("x", "*"):
            return float(stripped[1:]) * base
        return float(stripped)
    except ValueError:
        raise ParameterError(
            f"value {text!r} for parameter {name} is neither a number nor a scale factor like x0.5") from None


def check_parameter_name(name: str) -> None:
    """A ParameterError unless `name` is an admittance or time-warp parameter that may be overridden."""
    from ..experiments.trials import ADMITTANCE_FIELDS, TIME_WARP_FIELDS

    if name not in ADMITTANCE_FIELDS + TIME_WARP_FIELDS:
        raise ParameterError(f"unknown parameter {name!r}; valid: {', '.join(ADMITTANCE_FIELDS + TIME_WARP_FIELDS)}")


def resolve_overrides(items: Sequence[tuple[str, str]], condition: str = "normal") -> dict[str, float]:
    """{name: value} of [(name, "x5" | "1000"), ...]: a factor scales the parameter's value in
    `condition` (Table I, `base_value`). An unknown name or one given twice is a ParameterError."""
    from ..experiments.trials import base_value

    out: dict[str, float] = {}
    for name, text in items:
        check_parameter_name(name)
        if name in out:
            raise ParameterError(f"parameter {name!r} given twice")
        out[name] = scaled_value(name, text, base_value(name, condition))
    return out


def scene_overrides(items: Sequence[str], demo_scene: dict) -> dict[str, float]:
    """`--set FIELD=VALUE` items of an execution's scene as {field: absolute value}: a number, or
    "x<factor>" of the demonstration's value (e.g. tube_bending_stiffness=x4, wall_gap=0.045)."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParameterError(f"--set expects FIELD=VALUE (e.g. wall_gap=0.045 or tube_mass=x2); got {item!r}")
        base = demo_scene.get(name)
        if isinstance(base, bool) or not isinstance(base, (int, float)):
            scalars = sorted(k for k, v in demo_scene.items()
                             if isinstance(v, (int, float)) and not isinstance(v, bool))
            raise ParameterError(f"--set {name}: not a numeric field of the demonstration's scene; "
                                 f"valid: {', '.join(scalars)}")
        if name in out:
            raise ParameterError(f"--set {name} given twice")
        out[name] = scaled_value(name, text, float(base))
    return out
