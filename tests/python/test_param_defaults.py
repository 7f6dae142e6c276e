"""The defaults of the bound parameter structs, against what documents them: the paper's Sec. IV-B
and Table I where they apply, the field comments of the C++ headers (cpp/include/dlomimic/) and the
tables of docs/. Two checks: the Python objects hold DOCUMENTED (written out below with the source
of each value), and the headers' own initializers, read from the header text, are DOCUMENTED too,
so that a field nobody wrote down here, or a binding that sets its own default, fails."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim

from conftest import REPO_ROOT

INCLUDE = REPO_ROOT / "cpp" / "include" / "dlomimic"

#: Sec. IV-B: "The parameters in (4) ... are set to dtau = 1.2, dtau_min = 0.2 and p_tau = 10 m^-1"
#: (TimeWarp's parameters; its index tau is its state).
PAPER_TIME_WARP = {"delta_tau": 1.2, "delta_tau_min": 0.2, "p_tau": 10.0}

#: Sec. IV-B: m = 8 kg, d = 600 Ns/m, k = 400 N/m; M_o = diag(0.3), D_o = diag(40), K_o = diag(40); Table I's
#: normal row p_m = 100, p_d = 500, p_k = 1000. k_min, d_min: 0.1 k and 0.5 d (README, "Core API").
PAPER_NORMAL = {"m": 8.0, "d": 600.0, "k": 400.0, "p_m": 100.0, "p_d": 500.0, "p_k": 1000.0,
                "k_min": 40.0, "d_min": 300.0, "M_o": [0.3] * 3, "D_o": [40.0] * 3, "K_o": [40.0] * 3,
                "form": "paper", "passivity": "off", "tank_initial": 0.5, "tank_max": 1.0, "tank_min": 0.01,
                "tank_share": 1.0}

#: min_jerk_motion.hpp: mean speed 0.10 m/s, 0.5 rad/s, at least 0.3 s.
MIN_JERK = {"speed": 0.10, "angular_speed": 0.5, "min_duration": 0.3}

#: Struct -> (header, {field: documented default}); nested structs by their own tables.
DOCUMENTED = {
    "GripCheck": ("execution/grip_check.hpp", {
        "tube_diameter": 0.04,  # paper Sec. IV-B: the tube's outer radius R = 20 mm
        "opening_tolerance": 0.01}),
    "MinJerkParams": ("execution/min_jerk_motion.hpp", MIN_JERK),
    "SupportParams": ("execution/support_primitive.hpp", {
        "grip_force": 60.0, "loss_time": 0.1, "lift_first": True,
        "motion": {"speed": 0.08, "angular_speed": 0.5, "min_duration": 0.5}}),
    "GraspMotionParams": ("execution/grasp_motion.hpp", {
        "approach": 0.08, "grip_force": 60.0, "close_time": 0.6, "verify_time": 0.4, "tolerance": 0.05,
        "lift": 0.0, "lift_first": True, "settle_time": 0.2,
        "contact_force": 0.0,  # off: the paper's descent to the grasp pose (docs/execution.md)
        "motion": {"speed": 0.12, "angular_speed": 0.6, "min_duration": 0.4}}),
    "IdleParams": ("execution/idle_primitive.hpp", {
        "release_time": 0.5, "retreat": 0.06, "transfer_clearance": 0.03, "motion": MIN_JERK}),
    # docs/execution.md, the internal-force band's table.
    "InternalForceBand": ("execution/internal_force_regulator.hpp", {
        "enabled": False, "lower": -10.0, "upper": 10.0, "gain": 0.005, "max_offset": 0.10, "max_speed": 0.10}),
    # docs/control.md, the settle phase's table (beyond the paper: off).
    "SettleParams": ("control/haptic_primitive.hpp", {
        "enabled": False, "gain": 100.0, "max_force": 20.0, "tolerance": 0.005, "duration": 10.0}),
    "DifferentialIkParams": ("robot/differential_ik.hpp", {
        "damping_max": 0.05, "singular_threshold": 0.08, "posture_gain": 2.0, "limit_margin": 0.17,
        "limit_gain": 10.0}),
    "SafetyLimits": ("robot/safety.hpp", {
        "linear_speed": 0.3,  # docs/control.md: "SafetyLimits.linear_speed, 0.3 m/s"
        "angular_speed": 1.0, "linear_acceleration": 0.8, "angular_acceleration": 3.0,
        # a KUKA LWR 4's nominal rating, 110, 110, 128, 128, 204, 184, 184 deg/s, to 4 decimals
        "joint_velocity": [1.9199, 1.9199, 2.2340, 2.2340, 3.5605, 3.2114, 3.2114],
        "contact_force": 80.0}),  # docs/execution.md: "the 80 N safety stop"
    "TaskRunnerParams": ("execution/task_runner.hpp", {
        "admittance": PAPER_NORMAL, "time_warp": PAPER_TIME_WARP,
        "manipulate_grip_force": 60.0, "grasp": "GraspMotionParams", "support": "SupportParams",
        "idle": "IdleParams", "grip_check": "GripCheck", "timeout": 600.0, "block_capacity": 1000,
        "replay": False, "absolute_carry": False, "absolute_carry_height": False,
        "look_offset": [-0.10, 0.25, 0.05],  # docs/execution.md: (-0.10, +-0.25, 0.05) m
        "grasp_retries": 0,  # the paper's single try
        "retry_backoff": 0.05,  # docs/execution.md: "default 0.05 m, base +z"
        "internal_force_band": "InternalForceBand", "register_references": False,
        "settle": "SettleParams", "base_pose": [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}),
    "SegmentationParams": ("planning/segmentation.hpp", {"min_duration": 0.2, "speed_threshold": 0.02}),
    # docs/demonstrations.md: "M_v 3 kg, D_v 60 Ns/m, 0.03 Nms^2, 1.5 Nms; M_s 1 kg, D_s 300 Ns/m,
    # K_s 2000 N/m; 0.01, 3 Nms, 20 Nm/rad".
    "BilateralCouplingParams": ("teleop/bilateral_coupling.hpp", {
        "mass": 3.0, "damping": 60.0, "inertia": 0.03, "rotational_damping": 1.5, "slave_mass": 1.0,
        "slave_damping": 300.0, "slave_stiffness": 2000.0, "slave_inertia": 0.01, "slave_rotational_damping": 3.0,
        "slave_rotational_stiffness": 20.0}),
    "HandParams": ("teleop/teleop_session.hpp", {
        "stiffness": 1500.0, "damping": 120.0, "rotational_stiffness": 40.0, "rotational_damping": 2.5,
        "max_force": 60.0, "max_torque": 8.0, "reflex_force": 50.0}),
    "CartesianControllerParams": ("sim/cartesian_controller.hpp", {
        "ik": "DifferentialIkParams", "tracking_gain": 200.0, "max_joint_lead": 0.15, "limit_clearance": 0.01}),
}

BOUND = {"HandParams": sim.HandParams, "CartesianControllerParams": sim.CartesianControllerParams}

#: Header fields the binding does not expose (cpp/bindings/bind_task_runner.cpp): Python cannot read
#: or set them. Listed so that their check starts when they are bound (the test below then fails).
UNBOUND = {"SupportParams": {"motion"}}


def bound_class(name: str):
    return BOUND.get(name) or getattr(dlomimic.core, name)


def documented(name: str, bound_only: bool = False) -> dict:
    """The documented defaults of struct `name`, nested structs resolved to their tables;
    bound_only: without the UNBOUND fields."""
    return {field: documented(value, bound_only) if isinstance(value, str) and value in DOCUMENTED else value
            for field, value in DOCUMENTED[name][1].items()
            if not (bound_only and field in UNBOUND.get(name, ()))}


def python_value(value):
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.ndarray):
        return value.tolist()
    if type(value).__name__ in ("AdmittanceParams",):  # the passivity and form names, as strings
        return {field: python_value(getattr(value, field)) for field in PAPER_NORMAL}
    if type(value).__name__ == "TimeWarp":  # its parameters, not its state tau
        return {field: getattr(value, field) for field in PAPER_TIME_WARP}
    return {field: python_value(getattr(value, field)) for field in dir(value)
            if not field.startswith("_") and not callable(getattr(value, field))}


def assert_same(got, expected, where: str) -> None:
    if isinstance(expected, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(expected), (where, got, expected)
        for field in expected:
            assert_same(got[field], expected[field], f"{where}.{field}")
    elif isinstance(expected, list):
        np.testing.assert_array_equal(got, expected, err_msg=where)
    else:
        assert type(got) is type(expected) and got == expected, (where, got, expected)


@pytest.mark.parametrize("name", sorted(DOCUMENTED))
def test_the_bound_defaults_are_the_documented_ones(name):
    assert_same(python_value(bound_class(name)()), documented(name, bound_only=True), name)


@pytest.mark.parametrize("name", sorted(UNBOUND))
def test_the_unbound_fields_are_still_unbound(name):
    for field in UNBOUND[name]:
        assert field in DOCUMENTED[name][1] and not hasattr(bound_class(name)(), field), (
            f"{name}.{field} is bound now: remove it from UNBOUND so that its default is checked")


def test_the_paper_constants_reach_the_runner_and_the_time_warp():
    runner = dlomimic.core.TaskRunnerParams()
    paper = dlomimic.AdmittanceParams.paper("normal")
    assert_same(python_value(runner.admittance), python_value(paper), "TaskRunnerParams.admittance")
    warp = dlomimic.TimeWarp()
    assert python_value(runner.time_warp) == python_value(warp) == PAPER_TIME_WARP
    np.testing.assert_allclose(np.rad2deg(dlomimic.core.SafetyLimits().joint_velocity),
                               [110, 110, 128, 128, 204, 184, 184], atol=0.01)
    assert dlomimic.core.GripCheck().tube_diameter == 2 * sim.SceneParams().tube_radius  # the scene's tube


# --- the headers' initializers -----------------------------------------------------------------------

def paper_constants() -> dict:
    """The constants of control/paper_constants.hpp: {"paper::kMass": 8.0, "paper::kNormal.p_m": 100.0, ...}."""
    text = (INCLUDE / "control" / "paper_constants.hpp").read_text()
    values = {f"paper::{name}": float(value) for name, value in
              re.findall(r"inline constexpr double (k\w+) = ([-\d.eE]+);", text)}
    for name, _, p_m, p_d, p_k in re.findall(r'inline constexpr AdaptationGains (k\w+)\{"(\w+)", ([-\d.]+), '
                                              r'([-\d.]+), ([-\d.]+)\};', text):
        values |= {f"paper::{name}.p_m": float(p_m), f"paper::{name}.p_d": float(p_d),
                   f"paper::{name}.p_k": float(p_k)}
    return values


def struct_body(header: str, name: str) -> str:
    text = (INCLUDE / header).read_text()
    match = re.search(rf"^struct {name} \{{(.*?)^\}};", text, re.S | re.M)
    assert match, f"struct {name} not found in {header}"
    body = re.sub(r"//[^\n]*", "", match.group(1))  # comments
    while re.search(r"\{[^{}]*;[^{}]*\}", body):  # inline member function bodies
        body = re.sub(r"\([^()]*\)\s*const\s*\{[^{}]*\}", "() const;", body)
        body = re.sub(r"\{[^{}]*;[^{}]*\}", ";", body)
    return body


def header_value(expression: str | None, kind: str, constants: dict):
    """The value of a C++ default initializer (None: the type's own default)."""
    if expression is None:
        if kind == "TimeWarp":
            return time_warp_defaults(constants)
        if kind == "AdmittanceParams":
            return header_defaults("control/admittance_params.hpp", "AdmittanceParams", constants)
        return header_defaults(DOCUMENTED[kind][0], kind, constants)
    expression = " ".join(expression.split())
    for name, value in sorted(constants.items(), key=lambda item: -len(item[0])):
        expression = expression.replace(name, repr(value))
    if expression in ("true", "false"):
        return expression == "true"
    enum = re.fullmatch(r"(AdmittanceForm|PassivityMode)::(\w+)", expression)
    if enum:
        return enum.group(2).lower()
    vector = (re.fullmatch(r"\(Vector\d+d?\(\) << (.*)\)\.finished\(\)", expression)
              or re.fullmatch(r"Vector3\((.*)\)", expression))
    if vector:
        return [float(v) for v in vector.group(1).split(",")]
    constant = re.fullmatch(r"Vector3::Constant\((.*)\)", expression)
    if constant:
        return [float(eval(constant.group(1), {}))] * 3
    braced = re.fullmatch(r"\{(.*)\}", expression)
    if braced:  # aggregate initialisation, in the order of the struct's fields
        fields = list(header_defaults(DOCUMENTED[kind][0], kind, constants))
        return dict(zip(fields, (float(v) for v in braced.group(1).split(","))))
    value = eval(expression, {})  # a literal, or a product of the paper's constants
    return float(value) if kind == "double" else int(value) if kind in ("int", "std::uint64_t") else value


def time_warp_defaults(constants: dict) -> dict:
    """{parameter: default} of TimeWarp (a class): its constructor's default arguments."""
    text = (INCLUDE / "control" / "time_warp.hpp").read_text()
    signature = re.search(r"explicit TimeWarp\((.*?)\);", text, re.S)
    assert signature, "TimeWarp's constructor not found in control/time_warp.hpp"
    return {name: header_value(value, "double", constants)
            for name, value in re.findall(r"double (\w+) = ([\w:.]+)", signature.group(1))}


def header_defaults(header: str, name: str, constants: dict) -> dict:
    """{field: default} of struct `name` as its header declares them."""
    fields = {}
    for statement in struct_body(header, name).split(";"):
        declaration = re.fullmatch(r"\s*([\w:]+)\s+(\w+)\s*(?:=\s*(.+?))?\s*", statement, re.S)
        if declaration is None or declaration.group(1) in ("void", "static", "return"):
            continue
        kind, field, expression = declaration.groups()
        fields[field] = header_value(expression, kind, constants)
    return fields


@pytest.mark.parametrize("name", sorted(DOCUMENTED))
def test_every_field_the_header_declares_is_documented_here_with_its_value(name):
    header, _ = DOCUMENTED[name]
    declared = header_defaults(header, name, paper_constants())
    expected = documented(name)
    assert sorted(declared) == sorted(expected), f"{header}: {name} declares {sorted(declared)}"
    for field, value in declared.items():
        if isinstance(value, float) and isinstance(expected[field], float):
            assert math.isclose(value, expected[field], rel_tol=1e-12), (name, field, value)
        else:
            assert_same(value, expected[field], f"{name}.{field}")
