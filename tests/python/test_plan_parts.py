"""A plan knows its demonstration: `extract_plan` keeps every part its execution needs (the Grasp
carries, the Support motions, the references, the scene), `to_task_plan` uses them all and refuses
a plan that lacks one, and the session's reasons are one enum on both sides of the binding."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import dlomimic
from dlomimic import RunReason
from dlomimic.plan import extract_plan
from dlomimic.execution.result import REASONS, ExecutionResult
from dlomimic.execution.task_plan import to_task_plan


@pytest.fixture(scope="module")
def demo(demo_path):
    return dlomimic.Demonstration.load(demo_path)


@pytest.fixture(scope="module")
def plan(demo):
    return extract_plan(demo)


def _sample(demo, time: float) -> int:
    """The demonstration's sample at a segment boundary: the first with t >= time (clipped)."""
    return min(int(np.searchsorted(demo.t, time)), demo.n_samples - 1)


def test_the_plan_keeps_the_demonstrations_scene(demo, plan):
    assert plan.scene == demo.scene and plan.scene["tube_radius"] > 0 and plan.scene["markers"]


def test_every_grasp_carries_to_the_pose_at_the_end_of_its_state(demo, plan):
    for arm in ("left", "right"):
        grasps = [s for s in getattr(plan, arm) if s.primitive == "G"]
        assert grasps
        for step in grasps:
            np.testing.assert_array_equal(step.carry_to, demo.arm(arm).pose[_sample(demo, step.end)])


def test_every_support_has_the_demonstrated_motion_of_each_combined_state(demo, plan):
    checked = 0
    for arm in ("left", "right"):
        for step in (s for s in getattr(plan, arm) if s.primitive == "S"):
            states = [seg for seg in plan.segments if getattr(seg, arm) == "S" and step.start <= seg.start < step.end]
            assert [(m.start, m.end) for m in step.motions] == [(seg.start, seg.end) for seg in states]
            for motion in step.motions:
                np.testing.assert_array_equal(motion.start_pose, demo.arm(arm).pose[_sample(demo, motion.start)])
                np.testing.assert_array_equal(motion.end_pose, demo.arm(arm).pose[_sample(demo, motion.end)])
                checked += 1
    assert checked >= 2  # the offset layout's hand-overs: left and right supports


def test_the_task_plan_holds_every_carry_and_support_motion(demo, plan):
    task = to_task_plan(plan)
    assert len(task.steps) == len(plan.segments)
    for i, seg in enumerate(plan.segments):
        for arm in ("left", "right"):
            spec = getattr(task.steps[i], arm)
            if getattr(seg, arm) == "G":
                step = next(s for s in getattr(plan, arm) if s.start <= seg.start and seg.end <= s.end)
                np.testing.assert_array_equal(spec.carry_to, demo.arm(arm).pose[_sample(demo, step.end)])
            elif getattr(seg, arm) == "S":
                np.testing.assert_array_equal(spec.motion_start, demo.arm(arm).pose[_sample(demo, seg.start)])
                np.testing.assert_array_equal(spec.motion_end, demo.arm(arm).pose[_sample(demo, seg.end)])


def _without(plan, arm: str, primitive: str, **fields):
    steps = list(getattr(plan, arm))
    k = next(i for i, s in enumerate(steps) if s.primitive == primitive)
    steps[k] = dataclasses.replace(steps[k], **fields)
    return dataclasses.replace(plan, **{arm: steps}), steps[k]


def test_a_conversion_that_would_drop_a_carry_raises(plan):
    broken, step = _without(plan, "left", "G", carry_to=None)
    with pytest.raises(dlomimic.ParameterError,
                       match=rf"^to_task_plan: the left Grasp at {step.start:.3f}-{step.end:.3f} s has no carry "):
        to_task_plan(broken)


def test_a_conversion_that_would_drop_a_support_motion_raises(plan):
    broken, step = _without(plan, "right", "S", motions=())
    with pytest.raises(dlomimic.ParameterError,
                       match=rf"^to_task_plan: the right Support at {step.start:.3f}-{step.end:.3f} s has no motion "):
        to_task_plan(broken)


def test_run_plan_refuses_a_task_plan_without_a_scene(plan):
    class NoRobot(dlomimic.RobotInterface):
        pass

    class Blind:
        def locate(self, arm, spec):
            raise AssertionError("never asked")

    with pytest.raises(dlomimic.ParameterError, match=r"^run_plan: a TaskPlan carries no scene: pass scene="):
        dlomimic.run_plan(to_task_plan(plan), NoRobot(), Blind())
    with pytest.raises(dlomimic.ParameterError, match=r"^run_plan: the scene has no finite 'tube_radius'"):
        dlomimic.run_plan(to_task_plan(plan), NoRobot(), Blind(), scene={"base_x": 0.0, "base_y": 0.0, "base_yaw": 0.0})


def test_run_reason_is_one_enum_in_cpp_and_python():
    # The C++ enum's names, as bound: every reason a session ends with, and the runner's pauses.
    names = set(RunReason.__members__)
    assert {r.name for r in REASONS} | {"need_grasp_target", "block_full", "cycles_done"} == names
    assert len({int(r) for r in RunReason.__members__.values()}) == len(names)
    for name, member in RunReason.__members__.items():
        assert RunReason(int(member)) == member and member.name == name and RunReason(int(member)).name == name


def test_an_execution_result_round_trips_its_reason_through_its_dict():
    result = ExecutionResult(condition="", seed=None, constraint_1=None, constraint_2=None, time_s=1.0,
                             perturbation={}, peak_force=0.0, reason=RunReason.support_lost, message="m",
                             states_reached=1, states_total=2, wall_time_s=1.0)
    data = result.to_dict()
    assert data["reason"] == "support_lost"
    assert ExecutionResult(**data).reason == RunReason.support_lost
    with pytest.raises(dlomimic.ParameterError, match=r"^ExecutionResult.reason must be a dlomimic.RunReason, got 'nope'$"):
        ExecutionResult(**(data | {"reason": "nope"}))
