"""dlomimic: deformable linear object manipulation from one teleoperated demonstration.

The compiled core (`dlomimic._core`, C++ with pybind11) holds the variable admittance, the time
warping, the references, the segmentation, the robot interface and the task runner; this package
re-exports it and adds the Python orchestration (demonstrations, plans, the session loop
`run_plan`, perception, experiments, figures, the `dlomimic` command)::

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
# is in `dlomimic.core`; the packages below (`dlomimic.execution`, `dlomimic.simulation`, ...) hold the rest.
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
# core and NumPy; h5py comes with the first Demonstration, the simulator with the first execution
# (dlomimic.execution.simulated -> dlomimic.simulation.simulator), OpenCV and SciPy with its first
# look (dlomimic.perception.detection). The options of an execution load no simulator.
_LAZY = {
    "Demonstration": "recording.demonstration",
    "Plan": "plan",
    "extract_plan": "plan",
    "ExecutionResult": "execution.result",
    "SessionOptions": "execution.session",
    "run_plan": "execution.session",
    "PerturbationModel": "execution.perturbation",
    "ControlOptions": "execution.options",
    "RunOptions": "execution.options",
    "execute": "execution.simulated",
    "inspect_recording": "recording.inspection",
}
#: The packages reachable as attributes after a bare `import dlomimic` (`dlomimic.simulation.Simulator`),
#: loaded on first use.
_SUBMODULES = ("core", "recording", "plan", "execution", "simulation", "perception", "experiments", "figures",
               "benchmarks", "remote", "so3")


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

from ._lazy import lazy_attributes  # noqa: E402

#: `dir(dlomimic)` is the face only (the packages load on first use).
__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, _SUBMODULES, exported=__all__)
