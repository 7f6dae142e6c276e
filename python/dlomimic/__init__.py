"""dlomimic: deformable linear object manipulation from one teleoperated demonstration.

The compiled core (`dlomimic._core`, C++ with pybind11) holds the variable admittance, the time
warping, the references and the segmentation; this package re-exports it and adds the Python
orchestration (demonstrations, plans, experiments, plots, the `dlomimic` command).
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
    grasp_orientation,
    time_haptic_primitive_steps,
    ArmState,
    DifferentialIkParams,
    SafetyLimits,
    Error,
    InvalidSample,
    ParameterError,
    SafetyError,
    SimulationError,
    Status,
    __version__,
    Segment,
    SegmentationParams,
    admissible_transitions,
    segment,
)
from .demonstration import (
    Demonstration,
    DemonstrationError,
    DemonstrationRecoveredWarning,
    DemonstrationWriter,
)
from .plan import Plan, PlanStep, extract_plan
from .execution import ExecutionResult, Perturbation, execute

__all__ = [
    "AdmittanceParams",
    "BilateralCoupling",
    "BilateralCouplingParams",
    "HapticPrimitive",
    "TimeWarp",
    "Trajectory",
    "VariableAdmittance",
    "adapted_gains",
    "grasp_orientation",
    "time_haptic_primitive_steps",
    "ArmState",
    "DifferentialIkParams",
    "SafetyLimits",
    "Error",
    "InvalidSample",
    "ParameterError",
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
    "Perturbation",
    "execute",
]
