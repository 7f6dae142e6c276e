"""dlomimic: deformable linear object manipulation from one teleoperated demonstration.

The compiled core (`dlomimic._core`, C++ with pybind11) holds the variable admittance, the time
warping, the references and the segmentation; this package re-exports it and adds the Python
orchestration (demonstrations, plans, experiments, plots, the `dlomimic` command).
"""
from ._core import (
    AdmittanceParams,
    HapticPrimitive,
    TimeWarp,
    Trajectory,
    VariableAdmittance,
    adapted_gains,
    grasp_orientation,
    time_haptic_primitive_steps,
    Error,
    InvalidSample,
    ParameterError,
    SafetyError,
    SimulationError,
    Status,
    __version__,
)

__all__ = [
    "AdmittanceParams",
    "HapticPrimitive",
    "TimeWarp",
    "Trajectory",
    "VariableAdmittance",
    "adapted_gains",
    "grasp_orientation",
    "time_haptic_primitive_steps",
    "Error",
    "InvalidSample",
    "ParameterError",
    "SafetyError",
    "SimulationError",
    "Status",
    "__version__",
]
