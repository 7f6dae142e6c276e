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
from ._core import (
    AdmittanceParams,
    BilateralCoupling,
    BilateralCouplingParams,
    HapticPrimitive,
    TimeWarp,
    Trajectory,
    VariableAdmittance,
    adapted_gains,
    passivity_bound,
    stiffness_potential,
    grasp_orientation,
    time_haptic_primitive_steps,
    ArmState,
    RobotInterface,
    RunReason,
    CyclePacer,
    CycleTiming,
    ManualPacerClock,
    PacerClock,
    GraspMotionParams,
    GraspSpec,
    GripCheck,
    InternalForceBand,
    IdleParams,
    IdleSpec,
    ManipulateSpec,
    MinJerkParams,
    SupportParams,
    SupportSpec,
    TaskPlan,
    TaskRunner,
    TaskRunnerParams,
    TaskStep,
    DifferentialIkParams,
    SafetyLimits,
    Error,
    InvalidSample,
    ParameterError,
    RobotError,
    PassivityWarning,
    SafetyError,
    SimulationError,
    Status,
    __version__,
    Segment,
    SegmentationParams,
    admissible_transitions,
    segment,
)

# The Python orchestration loads on first use (PEP 562): `import dlomimic` needs only the compiled
# core and NumPy; h5py comes with the first Demonstration, the simulator wrappers with the first
# execution (dlomimic.execution -> dlomimic.sim), OpenCV and SciPy with its first look
# (dlomimic.vision). The options of an execution load no simulator.
_LAZY = {
    "Demonstration": "demonstration",
    "DemonstrationError": "demonstration",
    "DemonstrationRecoveredWarning": "demonstration",
    "DemonstrationWriter": "demonstration",
    "Plan": "plan",
    "PlanStep": "plan",
    "extract_plan": "plan",
    "ExecutionResult": "session",
    "SessionOptions": "session",
    "run_plan": "session",
    "to_task_plan": "task_plan",
    "Perturbation": "perturbation",
    "PerturbationModel": "perturbation",
    "ControlOptions": "execution_options",
    "RunOptions": "execution_options",
    "execute": "execution",
    "RecordingSummary": "inspection",
    "inspect_recording": "inspection",
}
#: Submodules reachable as attributes after a bare `import dlomimic` (`dlomimic.sim.Simulator`),
#: loaded on first use.
_SUBMODULES = ("demonstration", "plan", "execution", "sim", "vision", "experiments", "session", "perception",
               "task_plan", "perturbation", "execution_options", "execution_recording", "inspection", "plots",
               "bench", "replay", "so3", "render", "state_recording")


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
    return sorted(set(globals()) | set(_LAZY) | set(_SUBMODULES))


__all__ = [
    "AdmittanceParams",
    "BilateralCoupling",
    "BilateralCouplingParams",
    "HapticPrimitive",
    "TimeWarp",
    "Trajectory",
    "VariableAdmittance",
    "adapted_gains",
    "passivity_bound",
    "stiffness_potential",
    "grasp_orientation",
    "time_haptic_primitive_steps",
    "ArmState",
    "RobotInterface",
    "RunReason",
    "CyclePacer",
    "CycleTiming",
    "ManualPacerClock",
    "PacerClock",
    "GraspMotionParams",
    "GraspSpec",
    "GripCheck",
    "InternalForceBand",
    "IdleParams",
    "IdleSpec",
    "ManipulateSpec",
    "MinJerkParams",
    "SupportParams",
    "SupportSpec",
    "TaskPlan",
    "TaskRunner",
    "TaskRunnerParams",
    "TaskStep",
    "DifferentialIkParams",
    "SafetyLimits",
    "Error",
    "InvalidSample",
    "ParameterError",
    "RobotError",
    "PassivityWarning",
    "SafetyError",
    "SimulationError",
    "Status",
    "__version__",
    "Segment",
    "SegmentationParams",
    "admissible_transitions",
    "segment",
    "Demonstration",
    "DemonstrationError",
    "DemonstrationRecoveredWarning",
    "DemonstrationWriter",
    "Plan",
    "PlanStep",
    "extract_plan",
    "ExecutionResult",
    "SessionOptions",
    "run_plan",
    "to_task_plan",
    "Perturbation",
    "PerturbationModel",
    "ControlOptions",
    "RunOptions",
    "execute",
    "RecordingSummary",
    "inspect_recording",
]
