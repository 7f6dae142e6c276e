"""What an execution recording holds beyond the demonstration schema (`run_plan(record=PATH)`):

- `/execution/step` (T,) int32: the combined state (plan step index) of every recorded sample;
- `/execution` attrs `result` (the ExecutionResult as JSON) and `states` (JSON list of the
  combined states, "G_l S_r", ...);
- `/sim` attrs `constraint_1`, `constraint_2`: the task judge's verdict at the end (when judged);
- `/primitives/<i:04d>` (attrs `arm`, `reference_offset` (3,) [m]: what the reference registration
  moved the reference by, zeros when off): the haptic primitive logs (Fig. 7) of chunk i, time on
  the recorded clock, then tau, e, e_norm, m, d, k and the energy account (docs/control.md).

The demonstration reader (`dlomimic.Demonstration.load`) ignores these groups; `read_execution`
gives them back.
"""
from __future__ import annotations

import json
import math

import numpy as np

from .._core import TaskPlan
from .write_errors import H5_WRITE_OPTIONS

__all__ = ["write_execution_extras", "read_execution"]

ARMS = ("left", "right")


def write_execution_extras(path: str, steps: np.ndarray, runner, task: TaskPlan, result) -> None:
    """Adds to the closed recording `path` of `run_plan`: /execution/step (steps, (T,) int32),
    /execution attrs result (`result.to_dict()` as JSON) and states, the judge's verdict as sim
    attrs constraint_1/2, and /primitives/<i:04d> (the haptic log of every Manipulate chunk that
    started, `runner.haptic_log(i)`, time on the recorded clock)."""
    import h5py

    with h5py.File(path, "r+", **H5_WRITE_OPTIONS) as f:
        g = f.require_group("execution")
        g.create_dataset("step", data=steps)
        g.attrs["result"] = json.dumps(result.to_dict())
        g.attrs["states"] = json.dumps([f"{s.left.kind}_l {s.right.kind}_r" for s in task.steps])
        if result.constraint_1 is not None:  # the judge's verdict, where the simulator's is stored
            f["sim"].attrs["constraint_1"] = bool(result.constraint_1)
            f["sim"].attrs["constraint_2"] = bool(result.constraint_2)
        # The haptic primitives' logs (Fig. 7): /primitives/<i:04d>, time on the recorded clock.
        chunk_arm, chunk_start = {}, {}
        starts = runner.step_start_times
        for i, s in enumerate(task.steps):
            for arm in ARMS:
                spec = getattr(s, arm)
                if spec.kind == "M":
                    chunk_arm[spec.chunk] = arm
                    chunk_start[spec.chunk] = starts[i]
        for i in range(task.n_chunks):
            if i not in chunk_start or not math.isfinite(chunk_start[i]):
                continue
            log = runner.haptic_log(i)
            p = f.require_group("primitives").create_group(f"{i:04d}")
            p.attrs["arm"] = chunk_arm[i]
            p.attrs["reference_offset"] = np.asarray(runner.haptic_reference_offset(i), float)
            for key, value in log.items():
                p.create_dataset(key, data=value + (chunk_start[i] if key == "time" else 0.0))


def read_execution(path: str) -> dict | None:
    """The execution extras of a recording: {'result': dict, 'states': list[str], 'step': (T,)
    int array}; None for a recording without them (a demonstration)."""
    import h5py

    with h5py.File(path, "r") as f:
        if "execution" not in f:
            return None
        group = f["execution"]
        return {"result": json.loads(group.attrs["result"]) if "result" in group.attrs else None,
                "states": json.loads(group.attrs["states"]) if "states" in group.attrs else [],
                "step": np.asarray(group["step"]) if "step" in group else np.zeros(0, np.int32)}
