"""Type stubs of the compiled core dlomimic._core. Shapes in comments; units in the docstrings of
the C++ bindings. Each concept appends its section."""
from __future__ import annotations

import enum
from typing import Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
FloatArray = npt.NDArray[np.float64]

__version__: str

# ---- errors (bind_error.cpp) --------------------------------------------------------------
class Error(Exception): ...
class ParameterError(Error, ValueError): ...
class InvalidSample(Error, ValueError): ...
class SafetyError(Error, RuntimeError): ...
class SimulationError(Error, RuntimeError): ...
class PassivityWarning(UserWarning):
    """AdmittanceParams(passivity="off") whose passivity_bound is below SafetyLimits().linear_speed."""

class Status(enum.Enum):
    Ok: int
    InvalidInput: int
    Finished: int
    SafetyStop: int
    PhysicsError: int

# ---- control core (issue 2) ---------------------------------------------------------------
class AdmittanceParams:
    """Eqs. (1)-(3). Defaults: the paper's normal condition, k_min = 0.1 k, d_min = 0.5 d."""
    def __init__(self, *, m: float = 8.0, d: float = 600.0, k: float = 400.0, p_m: float = 100.0,
                 p_d: float = 500.0, p_k: float = 1000.0, k_min: Optional[float] = None,
                 d_min: Optional[float] = None, M_o: ArrayLike = ..., D_o: ArrayLike = ...,
                 K_o: ArrayLike = ..., form: Literal["paper", "tracking"] = "paper",
                 passivity: Literal["off", "tank"] = "off", tank_initial: float = 0.5,
                 tank_max: float = 1.0, tank_min: float = 0.01, tank_share: float = 1.0) -> None: ...
    @staticmethod
    def paper(condition: Literal["zero", "normal", "high"]) -> AdmittanceParams: ...
    @property
    def m(self) -> float: ...        # [kg]
    @property
    def d(self) -> float: ...        # [Ns/m]
    @property
    def k(self) -> float: ...        # [N/m]
    @property
    def p_m(self) -> float: ...      # [kg/m]
    @property
    def p_d(self) -> float: ...      # [Ns/m^2]
    @property
    def p_k(self) -> float: ...      # [N/m^2]
    @property
    def k_min(self) -> float: ...    # [N/m]
    @property
    def d_min(self) -> float: ...    # [Ns/m]
    @property
    def M_o(self) -> FloatArray: ... # (3,) [Nm s^2/rad]
    @property
    def D_o(self) -> FloatArray: ... # (3,) [Nm s/rad]
    @property
    def K_o(self) -> FloatArray: ... # (3,) [Nm/rad]
    @property
    def form(self) -> str: ...
    @property
    def passivity(self) -> str: ...     # "off" | "tank"
    @property
    def tank_initial(self) -> float: ...  # [J]
    @property
    def tank_max(self) -> float: ...      # [J]
    @property
    def tank_min(self) -> float: ...      # [J]
    @property
    def tank_share(self) -> float: ...    # [-]

def stiffness_potential(params: AdmittanceParams, s: float) -> float:
    """V(s) [J] of the stiffness force for |e| = s [m]."""
def passivity_bound(params: AdmittanceParams) -> float:
    """Speed [m/s] relative to the reference below which eqs. (1)-(3) are passive; inf for p_m = 0."""

def adapted_gains(params: AdmittanceParams, e: ArrayLike) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """(M, D, K), each (3, 3), for the translational error e (3,) [m]."""

class VariableAdmittance:
    def __init__(self, params: AdmittanceParams) -> None: ...
    def reset(self, pose: ArrayLike, twist: Optional[ArrayLike] = None) -> None: ...  # (7,), (6,)
    def step(self, pose_d: ArrayLike, wrench_d: ArrayLike, wrench: ArrayLike, dt: float) -> FloatArray:
        """(7,), (6,), (6,), [s] -> pose command (7,)."""
    @property
    def pose(self) -> FloatArray: ...    # (7,)
    @property
    def twist(self) -> FloatArray: ...   # (6,) [m/s, rad/s]
    @property
    def error(self) -> FloatArray: ...   # (6,) [m, rad]
    @property
    def gains(self) -> Tuple[FloatArray, FloatArray, FloatArray]: ...  # 3 x (3, 3)
    @property
    def params(self) -> AdmittanceParams: ...
    @property
    def energy(self) -> dict[str, float]: ...  # storage, storage_previous, withheld [J], power_* [W], tank [J]
    @property
    def mass(self) -> FloatArray: ...  # (3, 3) [kg] rendered by the last step

class TimeWarp:
    def __init__(self, delta_tau: float = 1.2, delta_tau_min: float = 0.2, p_tau: float = 10.0) -> None: ...
    def advance(self, e_norm: float, cycles: float = 1.0) -> float: ...
    def increment(self, e_norm: float) -> float: ...
    def reset(self) -> None: ...
    @property
    def tau(self) -> float: ...  # [samples]
    @property
    def delta_tau(self) -> float: ...
    @property
    def delta_tau_min(self) -> float: ...
    @property
    def p_tau(self) -> float: ...

class Trajectory:
    def __init__(self, poses: ArrayLike, wrenches: ArrayLike, dt: float) -> None: ...  # (T, 7), (T, 6), [s]
    def sample(self, tau: float) -> Tuple[FloatArray, FloatArray]: ...  # (7,), (6,)
    def slice(self, start: int, stop: int) -> Trajectory: ...
    def __len__(self) -> int: ...
    @property
    def duration(self) -> float: ...  # [s]
    @property
    def dt(self) -> float: ...        # [s]
    @property
    def poses(self) -> FloatArray: ...     # (T, 7) read-only
    @property
    def wrenches(self) -> FloatArray: ...  # (T, 6) read-only

class HapticPrimitive:
    def __init__(self, trajectory: Trajectory, params: AdmittanceParams, time_warp: TimeWarp,
                 log_capacity: int = 0) -> None: ...
    def reset(self, pose: ArrayLike, twist: Optional[ArrayLike] = None) -> None: ...
    def step(self, wrench: ArrayLike, dt: float) -> FloatArray: ...  # (6,), [s] -> (7,)
    @property
    def tau(self) -> float: ...
    @property
    def finished(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def pose_d(self) -> FloatArray: ...    # (7,)
    @property
    def wrench_d(self) -> FloatArray: ...  # (6,)
    @property
    def pose(self) -> FloatArray: ...      # (7,)
    @property
    def error(self) -> FloatArray: ...     # (6,)
    @property
    def admittance(self) -> VariableAdmittance: ...
    @property
    def trajectory(self) -> Trajectory: ...
    @property
    def log_dropped(self) -> int: ...
    @property
    def log(self) -> dict[str, FloatArray]: ...  # time, tau, e (n, 3), e_norm, m, d, k, storage, power_*, tank

def time_haptic_primitive_steps(primitive: HapticPrimitive, wrench: ArrayLike, dt: float, n: int) -> int:
    """Elapsed [ns] for n C++ steps (GIL released)."""

def grasp_orientation(R_ref: ArrayLike, n: ArrayLike) -> FloatArray:
    """(3, 3), (3,) -> (3, 3) with columns (n s a)."""

# ---- segmentation (bind_segmentation.cpp, issue 5) -------------------------------------------
Letter = Literal["G", "S", "M", "I"]

class SegmentationParams:
    min_duration: float  # [s] debouncing and folding time
    speed_threshold: float  # [m/s] an arm moves at or above this speed
    def __init__(self, *, min_duration: float = 0.2, speed_threshold: float = 0.02) -> None: ...
    def validate(self) -> None: ...

class Segment:
    def __init__(self, start: float, end: float, left: Letter, right: Letter) -> None: ...
    @property
    def start(self) -> float: ...  # [s]
    @property
    def end(self) -> float: ...  # [s]
    @property
    def left(self) -> Letter: ...
    @property
    def right(self) -> Letter: ...

def segment(t: ArrayLike, y_left: ArrayLike, y_right: ArrayLike, pos_left: ArrayLike, pos_right: ArrayLike,
            params: Optional[SegmentationParams] = None) -> list[Segment]:
    """t (T,) [s]; y_left, y_right (T,) grasp points [m], 0 = not grasped; pos_* (T, 3) [m]."""
def admissible_transitions() -> list[Tuple[str, str]]: ...

# ---- robot interface and safety (bind_robot_interface.cpp, bind_safety.cpp) -----------------
class ArmState:
    """Sensed state of one arm at a control cycle, robot base frame."""
    def __init__(self) -> None: ...
    @property
    def pose(self) -> FloatArray: ...  # (7,) [x y z qw qx qy qz] [m]
    @property
    def wrench(self) -> FloatArray: ...  # (6,) external wrench ON the end-effector [N, Nm]
    @property
    def q(self) -> FloatArray: ...  # (7,) [rad]
    @property
    def qd(self) -> FloatArray: ...  # (7,) [rad/s]
    @property
    def gripper_opening(self) -> float: ...  # [m]
    @property
    def gripper_command(self) -> float: ...  # 0 = open, > 0 closing force [N]
    @property
    def grasp_point(self) -> float: ...  # arc length held [m], 0 = not holding

class SafetyLimits:
    """Limits of every commanded motion; SafetyLimits(**fields), each finite and > 0."""
    linear_speed: float  # [m/s]
    angular_speed: float  # [rad/s]
    linear_acceleration: float  # [m/s^2]
    angular_acceleration: float  # [rad/s^2]
    joint_velocity: FloatArray  # (7,) [rad/s]
    contact_force: float  # stop threshold on |f| [N]
    def __init__(self, **fields: object) -> None: ...
    def validate(self) -> None: ...

class DifferentialIkParams:
    damping_max: float  # [m]
    singular_threshold: float  # [m]
    posture_gain: float  # [1/s]
    limit_margin: float  # [rad]
    limit_gain: float  # [1/s]
    def __init__(self) -> None: ...

# ---- teleoperation (issue 4): cpp/include/dlomimic/teleop/
class BilateralCouplingParams:
    mass: float
    damping: float
    inertia: float
    rotational_damping: float
    slave_mass: float
    slave_damping: float
    slave_stiffness: float
    slave_inertia: float
    slave_rotational_damping: float
    slave_rotational_stiffness: float
    def __init__(self, **kwargs: float) -> None: ...

class BilateralCoupling:
    def __init__(self, params: BilateralCouplingParams = ...) -> None: ...
    def reset(self, pose: np.ndarray) -> None: ...
    def step(self, f_master: np.ndarray, f_slave: np.ndarray, dt: float) -> np.ndarray: ...
    @property
    def master_pose(self) -> np.ndarray: ...
    @property
    def master_twist(self) -> np.ndarray: ...
    @property
    def slave_command(self) -> np.ndarray: ...
    @property
    def slave_offset(self) -> np.ndarray: ...
    @property
    def feedback(self) -> np.ndarray: ...
    @property
    def params(self) -> BilateralCouplingParams: ...
