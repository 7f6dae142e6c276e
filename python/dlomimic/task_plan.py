"""The C++ TaskPlan of a `dlomimic.plan.Plan` (`to_task_plan`): what `run_plan` executes.

One TaskStep per combined state of the plan; per arm the spec of its primitive: GraspSpec (the
demonstrated grasp pose and the arc length; with the demonstration, the carry to the pose at the end
of the grasp state), SupportSpec (with the demonstration, the demonstrated support motion),
ManipulateSpec (the chunk of the segment's own reference samples), IdleSpec (the rest pose). No
simulator is needed.
"""
from __future__ import annotations

import numpy as np

from ._core import GraspSpec, IdleSpec, ManipulateSpec, ParameterError, SupportSpec, TaskPlan

__all__ = ["to_task_plan"]


def _step_at(steps, start: float, end: float):
    for s in steps:
        if s.start <= start + 1e-9 and end <= s.end + 1e-9:
            return s
    raise ParameterError(f"no primitive of the plan covers the segment [{start}, {end}] s")


def to_task_plan(plan, demo=None) -> TaskPlan:
    """The C++ TaskPlan of a `dlomimic.plan.Plan`: one TaskStep per combined state; per arm G
    (reference grasp pose, arc length; with `demo`, the carry to the pose at the end of the grasp
    state), S, M (the chunk of the segment's own samples), I (rest)."""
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
                end_pose = (None if demo is None
                            else demo.arm(arm).pose[min(step.end_index, demo.n_samples - 1)].copy())
                specs[arm] = GraspSpec(grasp_pose=np.asarray(step.grasp_pose, float),
                                       arc_length=float(step.grasp_point), carry_to=end_pose)
            elif letter == "S" and demo is None:
                specs[arm] = SupportSpec()  # holds the pose the state begins with
            elif letter == "S":
                # The demonstrated support motion (presenting the tube), repeated relative to the
                # current pose before the other arm looks and grasps.
                k0 = min(int(np.searchsorted(demo.t, seg.start)), demo.n_samples - 1)
                k1 = min(int(np.searchsorted(demo.t, seg.end)), demo.n_samples - 1)
                poses = demo.arm(arm).pose
                specs[arm] = SupportSpec(motion_start=poses[k0].copy(), motion_end=poses[k1].copy())
            else:
                specs[arm] = IdleSpec(rest=np.asarray(step.setpoint, float))
        task.add_step(float(seg.start), float(seg.end), specs["left"], specs["right"])
    task.validate()
    return task
