"""Executing a plan: the session loop every robot shares and the simulated execution.

- `session`: `run_plan(plan, robot, locator)`, the 1 kHz loop over any `dlomimic.RobotInterface`,
  and its `SessionOptions`; `hooks` (`SessionHook`: what a robot or a caller adds to the loop) and
  `result` (`ExecutionResult`, `REASONS`) beside it;
- `task_plan`: the C++ `TaskPlan` of a `dlomimic.Plan`; `overrun_policy`: how late a real-time
  cycle may be;
- `simulated`: `execute(demo_or_plan, condition, seed)`, one execution in the simulator;
- `options` (`ControlOptions`, `RunOptions`, the conditions) and `perturbation`
  (`PerturbationModel`): what an execution is asked to do, loading no simulator;
- `forces` and `insertions`: the result's force and insertion fields.

The names load on first use (PEP 562): `import dlomimic.execution.options` loads neither the
simulator nor the session loop.
"""
from .._lazy import lazy_attributes

_LAZY = {
    "run_plan": "session",
    "SessionOptions": "session",
    "SessionHook": "hooks",
    "ExecutionResult": "result",
    "REASONS": "result",
    "execute": "simulated",
    "to_task_plan": "task_plan",
    "ControlOptions": "options",
    "RunOptions": "options",
    "CONDITIONS": "options",
    "PerturbationModel": "perturbation",
    "Perturbation": "perturbation",
}

__all__ = sorted(_LAZY)

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)
