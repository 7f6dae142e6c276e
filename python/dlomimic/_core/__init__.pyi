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

from . import sim as sim  # _core/sim.pyi (built with the simulation)
from . import so3 as so3  # _core/so3.pyi
from . import remote as remote  # _core/remote.pyi (built with ZeroMQ)

# ---- errors (bind_error.cpp) --------------------------------------------------------------
class Error(Exception): ...
class ParameterError(Error, ValueError): ...
class InvalidSample(Error, ValueError): ...
class SafetyError(Error, RuntimeError): ...
class SimulationError(Error, RuntimeError): ...
class RobotError(Error, RuntimeError): ...  # a Python RobotInterface method raised; names the call
class PassivityWarning(UserWarning):
    """AdmittanceParams(passivity="off") whose passivity_bound is below SafetyLimits().linear_speed."""

class Status(enum.Enum):
    Ok: int
    InvalidInput: int
    Finished: int
    SafetyStop: int
    PhysicsError: int

class RunReason(enum.Enum):
    """Why TaskRunner.run returned or a session stopped; members are named as recorded."""
    need_grasp_target: int
    block_full: int
    cycles_done: int
    done: int
    timeout: int
    safety_stop: int
    physics_error: int
    invalid_input: int
    grasp_failed: int
    support_lost: int
    robot_fault: int
    marker_not_found: int
    interrupted: int

# ---- control core ------------------------------------------------------------------------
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
    @staticmethod
    def fields() -> Tuple[str, ...]:
        """The keyword constructor's arguments in its order, each a field of the same name."""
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

class SettleParams:
    enabled: bool  # False: the paper's primitive
    gain: float  # [N/(m s)]
    max_force: float  # [N]
    tolerance: float  # [m]
    duration: float  # [s]
    def __init__(self) -> None: ...
    def validate(self) -> None: ...
    def __copy__(self) -> SettleParams: ...

class HapticPrimitive:
    def __init__(self, trajectory: Trajectory, params: AdmittanceParams, time_warp: TimeWarp,
                 log_capacity: int = 0, settle: SettleParams = ...) -> None: ...
    def reset(self, pose: ArrayLike, twist: Optional[ArrayLike] = None) -> None: ...
    def step(self, wrench: ArrayLike, dt: float) -> FloatArray: ...  # (6,), [s] -> (7,)
    reference_offset: FloatArray  # (3,) [m]; settable
    @property
    def tau(self) -> float: ...
    @property
    def finished(self) -> bool: ...  # the reference done and, settling, the phase ended
    @property
    def reference_done(self) -> bool: ...
    @property
    def settle_force(self) -> FloatArray: ...  # (3,) b [N]
    @property
    def settle_time(self) -> float: ...  # [s]
    @property
    def settle(self) -> SettleParams: ...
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

# ---- segmentation (bind_segmentation.cpp) ----------------------------------------------------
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

# ---- recorded streams (bind_recording_block.cpp) -----------------------------------------------
def recording_streams(execution: bool = False) -> list[Tuple[str, Optional[int], str]]:
    """(name, columns (None: a (T,) series), unit) of every recorded stream, `t` first; with
    execution=True the execution's `step` last."""

# ---- robot interface and safety (bind_robot_interface.cpp, bind_safety.cpp) -----------------
class ArmState:
    """Sensed state of one arm at a control cycle, robot base frame. Keywords only; not measured:
    q, qd and grasp_point default to NaN."""
    def __init__(self, *, pose: ArrayLike = ..., wrench: ArrayLike = ..., q: Optional[ArrayLike] = None,
                 qd: Optional[ArrayLike] = None, gripper_opening: float = 0.0, gripper_command: float = 0.0,
                 grasp_point: float = ...) -> None: ...
    pose: FloatArray  # (7,) [x y z qw qx qy qz] [m]
    wrench: FloatArray  # (6,) external wrench ON the end-effector [N, Nm]
    q: FloatArray  # (7,) [rad], NaN = not measured
    qd: FloatArray  # (7,) [rad/s], NaN = not measured
    gripper_opening: float  # [m]
    gripper_command: float  # 0 = open, > 0 closing force [N]
    grasp_point: float  # arc length held [m], 0 = not holding, NaN = not measured

Arm = Literal["left", "right"]
StatusLike = Union[None, bool, Status]

class RobotInterface:
    """Subclass in Python (call super().__init__()) or use a C++ backend (sim.SimRobot)."""
    def __init__(self) -> None: ...
    def time(self) -> float: ...  # [s]
    def period(self) -> float: ...  # [s]
    def state(self, arm: Arm) -> ArmState: ...
    def testbed_pose_estimate(self) -> FloatArray: ...  # (7,)
    def command_pose(self, arm: Arm, pose: ArrayLike) -> StatusLike: ...  # pose (7,)
    def command_gripper(self, arm: Arm, force: float) -> StatusLike: ...  # [N]
    def step(self) -> StatusLike: ...
    def fault(self) -> str: ...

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

# ---- teleoperation: cpp/include/dlomimic/teleop/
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

# ---- execution (bind_task_runner.cpp): cpp/include/dlomimic/execution/
class GripCheck:
    tube_diameter: float  # [m]
    opening_tolerance: float  # [m]
    def __init__(self) -> None: ...
    def holding(self, gripper_opening: float) -> bool: ...

class MinJerkParams:
    speed: float  # [m/s]
    angular_speed: float  # [rad/s]
    min_duration: float  # [s]
    def __init__(self) -> None: ...

class GraspMotionParams:
    approach: float  # [m]
    grip_force: float  # [N]
    close_time: float  # [s]
    verify_time: float  # [s]
    tolerance: float  # [m]
    lift: float  # [m]
    lift_first: bool
    settle_time: float  # [s]
    contact_force: float  # [N], 0: off
    motion: MinJerkParams
    def __init__(self) -> None: ...

class SupportParams:
    grip_force: float  # [N]
    loss_time: float  # [s]
    def __init__(self) -> None: ...

class IdleParams:
    release_time: float  # [s]
    retreat: float  # [m]
    transfer_clearance: float  # [m]
    motion: MinJerkParams
    def __init__(self) -> None: ...

class GraspSpec:
    def __init__(self, grasp_pose: ArrayLike, arc_length: float, carry_to: Optional[ArrayLike] = None) -> None: ...
    @property
    def kind(self) -> Literal["G"]: ...
    @property
    def grasp_pose(self) -> FloatArray: ...  # (7,) base frame
    @property
    def arc_length(self) -> float: ...  # [m]
    @property
    def carry_to(self) -> Optional[FloatArray]: ...  # (7,) or None: no carry

class SupportSpec:
    def __init__(self, motion_start: Optional[ArrayLike] = None, motion_end: Optional[ArrayLike] = None) -> None: ...
    @property
    def kind(self) -> Literal["S"]: ...
    @property
    def motion_start(self) -> Optional[FloatArray]: ...  # (7,) or None: holds
    @property
    def motion_end(self) -> Optional[FloatArray]: ...  # (7,) or None: holds

class ManipulateSpec:
    def __init__(self, chunk: int) -> None: ...
    @property
    def kind(self) -> Literal["M"]: ...
    @property
    def chunk(self) -> int: ...

class IdleSpec:
    def __init__(self, rest: ArrayLike) -> None: ...
    @property
    def kind(self) -> Literal["I"]: ...
    @property
    def rest(self) -> FloatArray: ...  # (7,) base frame

#: One arm's primitive within a combined state (TaskStep.left / .right, TaskPlan.add_step).
PrimitiveSpec = Union[GraspSpec, SupportSpec, ManipulateSpec, IdleSpec]

class TaskStep:
    start: float  # [s]
    end: float  # [s]
    left: PrimitiveSpec
    right: PrimitiveSpec

class TaskPlan:
    def __init__(self) -> None: ...
    def add_chunk(self, trajectory: Trajectory) -> int: ...
    def add_step(self, start: float, end: float, left: PrimitiveSpec, right: PrimitiveSpec) -> None: ...
    def validate(self) -> None: ...
    @property
    def steps(self) -> list[TaskStep]: ...
    @property
    def n_chunks(self) -> int: ...
    def chunk(self, i: int) -> Trajectory: ...

class InternalForceBand:
    enabled: bool
    lower: float  # f_lo [N]
    upper: float  # f_hi [N]
    gain: float  # [m/(N s)]
    max_offset: float  # [m]
    max_speed: float  # [m/s]
    def __init__(self) -> None: ...
    def validate(self) -> None: ...
    def __copy__(self) -> InternalForceBand: ...

class TaskRunnerParams:
    admittance: AdmittanceParams
    time_warp: TimeWarp  # eq. (4), the paper's 1.2, 0.2, 10 by default
    manipulate_grip_force: float  # [N]
    grasp: GraspMotionParams
    support: SupportParams
    idle: IdleParams
    grip_check: GripCheck
    timeout: float  # [s]
    block_capacity: int
    look_offset: FloatArray  # (3,) [m]
    replay: bool
    absolute_carry: bool
    absolute_carry_height: bool
    grasp_retries: int
    retry_backoff: float  # [m]
    internal_force_band: InternalForceBand
    register_references: bool
    settle: SettleParams
    base_pose: FloatArray  # (7,)
    def __init__(self) -> None: ...
    def validate(self) -> None: ...
    def __copy__(self) -> TaskRunnerParams: ...

class CycleTiming:
    cycles: int
    overruns: int
    max_cycle: float  # [s]
    p99_cycle: float  # [s]
    max_overrun: float  # [s]
    last_overrun: float  # [s]

class PacerClock: ...

class ManualPacerClock(PacerClock):
    def __init__(self, start: float = 0.0) -> None: ...
    def advance(self, seconds: float) -> None: ...
    @property
    def now(self) -> float: ...  # [s]
    @property
    def now_ns(self) -> int: ...
    @property
    def sleeps(self) -> int: ...

class CyclePacer:
    def __init__(self, period: float, max_overrun: float, clock: Optional[PacerClock] = None) -> None: ...
    def start(self) -> None: ...
    def finish_cycle(self) -> bool: ...
    def timing(self) -> CycleTiming: ...
    period: float
    max_overrun: float

class TaskRunner:
    def __init__(self, robot: RobotInterface, plan: TaskPlan, params: TaskRunnerParams = ...) -> None: ...
    def run(self, max_cycles: int, pacer: Optional[CyclePacer] = None) -> RunReason: ...
    def set_grasp_target(self, arm: Arm, pose: ArrayLike) -> None: ...
    pending_grasp_arm: str
    pending_grasp: Optional[GraspSpec]
    current_step: int
    grasp_attempt: int
    last_grasp_failure: str
    cycles: int
    start_time: float  # [s]
    last_time: float  # [s]
    elapsed: float  # [s]
    message: str
    peak_force: list[float]  # [N]
    peak_force_by_kind: dict[str, dict[str, Optional[float]]]  # [N]
    internal_force_peak: Optional[dict[str, float]]  # force [N], time [s], step
    internal_force_offset_peak: Optional[float]  # [m]; None: internal_force_band off
    reference_offset: FloatArray  # (3,) [m]
    def grasp_offset(self, arm: str) -> FloatArray: ...  # (3,) [m]
    safety_stop: Optional[dict[str, object]]  # step, arm, force [N], time [s]
    step_start_times: list[float]  # [s]
    block_size: int
    n_haptic: int
    def block(self) -> dict[str, FloatArray]: ...
    def clear_block(self) -> None: ...
    def haptic_log(self, chunk: int) -> dict[str, FloatArray]: ...
    def haptic_reference_offset(self, chunk: int) -> FloatArray: ...  # (3,) [m]
