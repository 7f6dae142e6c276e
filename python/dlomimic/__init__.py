"""dlomimic: deformable linear object manipulation from one teleoperated demonstration.

The compiled core (`dlomimic._core`, C++ with pybind11) holds the variable admittance, the time
warping, the references, the segmentation, the robot interface and the task runner; this package
re-exports it and adds the Python orchestration (demonstrations, plans, the session loop
`run_plan`, perception, experiments, plots, the `dlomimic` command)::

    import dlomimic

    demo = dlomimic.Demonstration.load("demo.h5")      # dlomimic demo record --out demo.h5
    plan = dlomimic.extract_plan(demo)                  # G/S/M/I primitives per arm
    result = dlomimic.execute(demo, "normal", seed=0,   # one execution in the simulator
                              run=dlomimic.RunOptions(record="execution.h5"))
    print(plan, result, dlomimic.inspect_recording("execution.h5"), sep="\n")

The command line (`dlomimic ...`, `python -m dlomimic ...`) lives in `dlomimic.cli` and only wires
arguments to these functions.
"""
# The face: the names a user scripts with (the README's tour). Everything else of the compiled core
# is in `dlomimic.core`; the Python modules below keep their own names (dlomimic.task_plan, ...).
from ._core import (
    AdmittanceParams,
    ArmState,
    Error,
    HapticPrimitive,
    InvalidSample,
    ParameterError,
    RobotError,
    RobotInterface,
    RunReason,
    SafetyError,
    SimulationError,
    TimeWarp,
    VariableAdmittance,
    __version__,
)

# The Python orchestration loads on first use (PEP 562): `import dlomimic` needs only the compiled
# core and NumPy; h5py comes with the first Demonstration, the simulator wrappers with the first
# execution (dlomimic.execution -> dlomimic.sim), OpenCV and SciPy with its first look
# (dlomimic.perception.detection). The options of an execution load no simulator.
_LAZY = {
    "Demonstration": "recording.demonstration",
    "Plan": "plan",
    "extract_plan": "plan",
    "ExecutionResult": "session",
    "SessionOptions": "session",
    "run_plan": "session",
    "PerturbationModel": "perturbation",
    "ControlOptions": "execution_options",
    "RunOptions": "execution_options",
    "execute": "execution",
    "inspect_recording": "recording.inspection",
}
#: Submodules reachable as attributes after a bare `import dlomimic` (`dlomimic.sim.Simulator`),
#: loaded on first use.
_SUBMODULES = ("core", "recording", "plan", "execution", "sim", "experiments", "session", "perception",
               "task_plan", "perturbation", "execution_options", "plots",
               "bench", "replay", "so3", "render")


def __getattr__(name: str):
    import importlib

    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'dlomimic' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    """The face only (the submodules load on first use: `dlomimic.core`, `dlomimic.sim`, ...)."""
    return sorted(__all__)


__all__ = [
    "Demonstration",
    "extract_plan",
    "Plan",
    "run_plan",
    "SessionOptions",
    "RobotInterface",
    "ArmState",
    "RunReason",
    "ExecutionResult",
    "execute",
    "PerturbationModel",
    "ControlOptions",
    "RunOptions",
    "inspect_recording",
    "AdmittanceParams",
    "VariableAdmittance",
    "HapticPrimitive",
    "TimeWarp",
    "Error",
    "ParameterError",
    "InvalidSample",
    "RobotError",
    "SafetyError",
    "SimulationError",
]
