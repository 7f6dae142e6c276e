"""The simulated testbed's parameters as a user gives them (`dlomimic scene`, `dlomimic.simulation.SceneParams`).

`scene_params(fields, layout)`: the paper's defaults (`dlomimic.simulation.SceneParams()`), then the named
testbed layout (`dlomimic.simulation.constraint_layout`), then `fields` (name -> JSON value, e.g. a file
written by `SceneParams.to_dict()`, or `--set field=value` overrides read by `dlomimic.cli.text`),
each checked against the type of the field's default before it reaches C++.
"""
from __future__ import annotations

import json
import math

#: The testbed layouts, `dlomimic.simulation.CONSTRAINT_LAYOUTS` with the default first (spelled out so that
#: the commands' `--help` does not load the compiled module); a test keeps them equal.
LAYOUTS = ("offset", "inline")

def scene_params(fields: dict, layout: str | None = None):
    """SceneParams from defaults, an optional named layout, then `fields` (name -> JSON value),
    each checked against the type of the field's default before it reaches C++ (ParameterError
    names the field)."""
    from .. import ParameterError
    from .simulator import SceneParams, constraint_layout

    defaults = SceneParams().to_dict()
    merged = {} if layout is None else {"constraints": [{"x": c.x, "y": c.y, "yaw": c.yaw}
                                                        for c in constraint_layout(layout)]}
    merged.update(fields)
    for key, value in merged.items():
        if key not in defaults:
            raise ParameterError(f"unknown SceneParams field '{key}'; valid: {', '.join(sorted(defaults))}")
        check_value(key, value, defaults[key])
    return SceneParams.from_dict(merged)


def execution_scene(demo_scene: dict, overrides: dict):
    """SceneParams of an execution: the demonstration's scene with `overrides` (field -> absolute
    value, e.g. {"tube_bending_stiffness": 0.05, "wall_gap": 0.045}) for the execution only; the
    demonstration stays the nominal one. Checked like `scene_params`, and a tube that no longer
    fits between the open fingers (its diameter with the marker rings at least the maximum
    opening, 2 x gripper_stroke) or through the constraints' walls (wall_gap at most its diameter)
    is a ParameterError naming the field."""
    from .. import ParameterError
    from ..perception import MARKER_THICKNESS

    params = scene_params(dict(demo_scene) | dict(overrides))
    diameter = 2.0 * (params.tube_radius + MARKER_THICKNESS)
    if diameter >= 2.0 * params.gripper_stroke:
        raise ParameterError(f"the tube no longer fits the gripper: diameter {diameter:g} m with its markers >= "
                             f"the maximum opening 2 x gripper_stroke = {2.0 * params.gripper_stroke:g} m")
    if params.wall_gap <= 2.0 * params.tube_radius:
        raise ParameterError(f"SceneParams.wall_gap {params.wall_gap:g} m must exceed the tube's diameter "
                             f"{2.0 * params.tube_radius:g} m")
    return params


def fields_markdown() -> str:
    """docs/scene_params.md: the table of SceneParams' scalar fields, generated from the C++ field
    table (SceneParams.fields()); tests/python/test_scene.py checks that the file is current.
    Regenerate with ``python -c "from dlomimic.simulation.scene import fields_markdown as f; open('docs/scene_params.md', 'w').write(f())"``."""
    from .simulator import SceneParams

    lines = ["# SceneParams fields", "",
             "Generated from the C++ field table (`cpp/src/sim/scene.cpp`, `scene_fields()`) by",
             "`dlomimic.simulation.scene.fields_markdown()`; the lists `constraints` (ConstraintPlacement x, y [m],",
             "yaw [rad]) and `markers` (TubeMarker arc_length [m], color_a, color_b RGB in [0, 1]) are not",
             "scalars. `SceneParams(**fields)`, `to_dict()` and `from_dict()` take these names.", "",
             "| field | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for field in SceneParams.fields():
        lines.append(f"| `{field['name']}` | {field['type']} | {field['default']!r} | {field['unit']} | {field['doc']} |")
    return "\n".join(lines) + "\n"


def _kind(default) -> str:
    if isinstance(default, bool):
        return "true or false"
    if isinstance(default, int):
        return "an integer"
    if isinstance(default, float):
        return "a finite number"
    if isinstance(default, str):
        return "a string"
    if isinstance(default, list):
        return "a list"
    if isinstance(default, dict):
        return "an object"
    return type(default).__name__


def check_value(name: str, value, default) -> None:
    """Raises ParameterError unless `value` has the JSON type of `default` (recursively: list
    items like the default's first item, object fields like the default's)."""
    from .. import ParameterError

    def fail() -> None:
        raise ParameterError(f"SceneParams.{name} must be {_kind(default)}, got {json.dumps(value)}")

    if isinstance(default, bool):
        if not isinstance(value, bool):
            fail()
    elif isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            fail()
    elif isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            fail()
    elif isinstance(default, str):
        if not isinstance(value, str):
            fail()
    elif isinstance(default, list):
        if not isinstance(value, list):
            fail()
        if default:
            for index, item in enumerate(value):
                check_value(f"{name}[{index}]", item, default[0])
    elif isinstance(default, dict):
        if not isinstance(value, dict):
            fail()
        for key, item in value.items():
            if key not in default:
                raise ParameterError(f"SceneParams.{name} has no field '{key}'; valid: {', '.join(sorted(default))}")
            check_value(f"{name}.{key}", item, default[key])
