"""Bound properties that return arrays return copies, or say in their docstring that they are a
view (issue 12: no aliasing surprises)."""
import inspect

import numpy as np

import dlomimic
from dlomimic import _core
from dlomimic._core import sim

REST = np.array([0.4, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0])


def test_twist_appended_every_step_keeps_each_steps_value():
    va = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams())
    va.reset(REST)
    push = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    twists, poses, errors = [], [], []
    for _ in range(5):
        va.step(REST, np.zeros(6), push, 0.001)
        twists.append(va.twist)
        poses.append(va.pose)
        errors.append(va.error)
    for rows in (twists, poses, errors):
        rows = np.array(rows)
        assert np.all(np.abs(np.diff(rows, axis=0)).max(axis=1) > 0), rows  # every step differs
    assert twists[-1][0] > twists[0][0] > 0  # the push accelerates +x


def instances():
    """One instance of every default-constructible bound class, and of the stateful ones."""
    for module in (_core, sim):
        for name, cls in inspect.getmembers(module, inspect.isclass):
            try:
                yield name, cls()
            except Exception:  # needs arguments
                pass
    va = dlomimic.VariableAdmittance(dlomimic.AdmittanceParams())
    va.reset(REST)
    yield "VariableAdmittance", va
    trajectory = dlomimic.core.Trajectory(np.tile(REST, (10, 1)), np.zeros((10, 6)), 0.001)
    yield "Trajectory", trajectory
    yield "HapticPrimitive", dlomimic.HapticPrimitive(trajectory, dlomimic.AdmittanceParams(), dlomimic.TimeWarp())
    yield "GraspSpec", dlomimic.core.GraspSpec(REST, arc_length=0.5, carry_to=REST)
    yield "SupportSpec", dlomimic.core.SupportSpec(motion_start=REST, motion_end=REST)
    yield "IdleSpec", dlomimic.core.IdleSpec(REST)
    simulator = sim.Simulator(sim.SceneParams())
    yield "Simulator", simulator
    robot = sim.SimRobot(simulator)
    robot.step()
    yield "SimRobot", robot
    yield "ArmState (SimRobot.state)", robot.state("left")


def test_no_array_property_aliases_state_unless_its_docstring_says_view():
    checked = 0
    for label, obj in instances():
        for name, attr in inspect.getmembers(type(obj)):
            if name.startswith("_") or not isinstance(attr, property):
                continue
            try:
                first, second = getattr(obj, name), getattr(obj, name)
            except Exception:  # e.g. a property that needs a started object
                continue
            if not isinstance(first, np.ndarray):
                continue
            checked += 1
            if np.shares_memory(first, second):
                assert "view" in (attr.__doc__ or ""), f"{label}.{name} returns a view of C++ state without saying so"
    assert checked >= 20  # the ArmState, params, admittance, primitive and simulator arrays
