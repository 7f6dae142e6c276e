"""The C++ TaskPlan of a `dlomimic.plan.Plan` (`to_task_plan`): what `run_plan` executes.

One TaskStep per combined state of the plan; per arm the spec of its primitive: GraspSpec (the
demonstrated grasp pose, the arc length and the carry to the pose at the end of the grasp state),
SupportSpec (the demonstrated support motion of that combined state), ManipulateSpec (the chunk of
the segment's own reference samples), IdleSpec (the rest pose). Every part comes from the plan
itself (`extract_plan` puts them there); a plan that lacks one is refused with a ParameterError
naming the step, never executed with the part left out. No simulator is needed.
"""
from __future__ import annotations

import numpy as np

from .._core import GraspSpec, IdleSpec, ManipulateSpec, ParameterError, SupportSpec, TaskPlan

__all__ = ["to_task_plan"]


def _step_at(steps, start: float, end: float):
    for s in steps:
        if s.start <= start + 1e-9 and end <= s.end + 1e-9:
            return s
    raise ParameterError(f"no primitive of the plan covers the segment [{start}, {end}] s")


def _motion_at(step, arm: str, start: float):
    for motion in step.motions:
        if abs(motion.start - start) <= 1e-9:
            return motion
    raise ParameterError(f"to_task_plan: the {arm} Support at {step.start:.3f}-{step.end:.3f} s has no motion for the "
                         f"combined state starting at {start:.3f} s (PlanStep.motions); extract_plan(demo) records "
                         f"it, or build a TaskPlan by hand with SupportSpec()")


def to_task_plan(plan) -> TaskPlan:
    """The C++ TaskPlan of a `dlomimic.plan.Plan`: one TaskStep per combined state; per arm G
    (reference grasp pose, arc length, the carry to the pose at the end of the grasp state), S (the
    demonstrated motion), M (the chunk of the segment's own samples), I (rest). Raises
    ParameterError if a Grasp has no carry or a Support no motion."""
    task = TaskPlan()
    for seg in plan.segments:
        specs = {}
        for arm in ("left", "right"):
            letter = getattr(seg, arm)
            step = _step_at(getattr(plan, arm), seg.start, seg.end)
            if letter == "M":
                ref = step.reference
                k0 = int(round((seg.start - step.start) * plan.rate_hz))
                k1 = int(round((seg.end - step.start) * plan.rate_hz)) + 1
                k0, k1 = max(0, k0), min(len(ref), max(k1, k0 + 2))
                chunk = ref if (k0 == 0 and k1 == len(ref)) else ref.slice(k0, k1)
                specs[arm] = ManipulateSpec(chunk=task.add_chunk(chunk))
            elif letter == "G":
                # The pose at the end of the grasp state (a hand-over: carried while the other arm
                # still supports), repeated relative to the vision-based grasp.
                if step.carry_to is None:
                    raise ParameterError(f"to_task_plan: the {arm} Grasp at {step.start:.3f}-{step.end:.3f} s has no "
                                         f"carry (PlanStep.carry_to); extract_plan(demo) records it, or build a "
                                         f"TaskPlan by hand with GraspSpec(carry_to=None)")
                specs[arm] = GraspSpec(grasp_pose=np.asarray(step.grasp_pose, float),
                                       arc_length=float(step.grasp_point), carry_to=np.array(step.carry_to, float))
            elif letter == "S":
                # The demonstrated support motion (presenting the tube), repeated relative to the
                # current pose before the other arm looks and grasps.
                motion = _motion_at(step, arm, float(seg.start))
                specs[arm] = SupportSpec(motion_start=np.array(motion.start_pose, float),
                                         motion_end=np.array(motion.end_pose, float))
            else:
                specs[arm] = IdleSpec(rest=np.asarray(step.setpoint, float))
        task.add_step(float(seg.start), float(seg.end), specs["left"], specs["right"])
    task.validate()
    return task
