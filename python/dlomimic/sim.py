"""The MuJoCo simulation of the paper's tube-mounting testbed (`dlomimic._core.sim`, C++).

- `SceneParams(**fields)`: every number of the scene (defaults = the paper's setup, Sec. IV-A/B);
  `to_dict()` / `SceneParams.from_dict(d)` round-trip through JSON-able dicts (recordings store the
  scene this way). `generate_mjcf(params)` gives the MJCF text.
- `Simulator(params)`: steps the physics (`step(n)`, GIL released), senses per arm ('left' /
  'right') in the robot base frame: `ee_pose` (7,) [x y z qw qx qy qz], `joint_positions` (7,)
  [rad], `wrench` (6,) [N, Nm], `gripper_opening` [m], `grasp_point` [m]; takes
  `set_joint_targets(arm, q)` (7,) [rad] and `set_gripper(arm, force)` [N]; ground truth:
  `tube_centerline(frame)` (N+1, 3) [m], `constraint_status()`, `testbed_pose()`.
  MuJoCo warnings raise `dlomimic.SimulationError` naming the time and the warning.
- `SimRobot(simulator, ...)`: the simulated robot, a `dlomimic.RobotInterface` (run_plan drives it).
- `SimCamera(simulator, width, height, depth_noise, seed)`: the head camera as a
  `dlomimic.perception.Camera` (for `VisionLocator`).
"""
from __future__ import annotations

import numpy as np

from ._core import ParameterError
from ._core import sim as _sim

ARM_JOINT_LIMITS = _sim.ARM_JOINT_LIMITS
ARM_JOINT_TORQUE_LIMITS = _sim.ARM_JOINT_TORQUE_LIMITS
ARM_JOINT_VELOCITY_LIMITS = _sim.ARM_JOINT_VELOCITY_LIMITS
CameraIntrinsics = _sim.CameraIntrinsics
ConstraintFacts = _sim.ConstraintFacts
ConstraintPlacement = _sim.ConstraintPlacement
SceneFacts = _sim.SceneFacts
SceneParams = _sim.SceneParams
SimState = _sim.SimState
Simulator = _sim.Simulator
TubeMarker = _sim.TubeMarker
enable_stage_timers = _sim.enable_stage_timers
HandParams = _sim.HandParams
TeleopSession = _sim.TeleopSession
# Cartesian control and the safety layer on the simulated robot (sim_robot.hpp): `SimRobot(sim,
# limits=dlomimic.SafetyLimits(), control=CartesianControllerParams(), testbed_noise=0.005, seed=0)`.
CartesianControllerParams = _sim.CartesianControllerParams
SimRobot = _sim.SimRobot
camera_intrinsics = _sim.camera_intrinsics
generate_mjcf = _sim.generate_mjcf
home_posture = _sim.home_posture
# Named testbed layouts (docs/simulation.md): `constraint_layout("offset" | "inline")` -> the list
# for SceneParams.constraints; "offset" is SceneParams' default.
constraint_layout = _sim.constraint_layout
CONSTRAINT_LAYOUTS = tuple(_sim.CONSTRAINT_LAYOUTS)
# Rendering (renderer.hpp, viewer.hpp): `Simulator.render_rgbd(camera="head", depth_noise=0.0,
# seed=0) -> RgbdFrame` (rgb (H, W, 3) uint8, depth (H, W) float32 [m], intrinsics, camera_pose (7,)
# world, backproject(u, v, depth), backproject_pixels(uv, depth)); `Renderer(sim, w, h)` for other
# sizes; `Viewer(sim)` the GLFW window. One process uses offscreen rendering or a window, not both.
KeyEvent = _sim.KeyEvent
Renderer = _sim.Renderer
RgbdFrame = _sim.RgbdFrame
VIEWER_CONTROLS = _sim.VIEWER_CONTROLS
Viewer = _sim.Viewer


class SimCamera:
    """A camera of the simulator as a `dlomimic.perception.Camera`: ``capture()`` renders RGB-D of the
    current state (``width`` x ``height`` px, default the scene's camera size) and adds Gaussian depth
    noise of std ``depth_noise`` [m], seeded per capture (capture k uses ``seed * 1000 + k``, so a
    session's frames are reproducible); ``pose()`` is the camera pose in the robot base frame at the
    last capture (the head camera is on the robot, its pose is known exactly), in MuJoCo's optical
    frame convention (``optical_frame = "opengl"``: x right, y up, looking along -z)."""

    optical_frame = "opengl"

    def __init__(self, simulator, width: int | None = None, height: int | None = None,
                 depth_noise: float = 0.0, seed: int = 0, *, camera: str = "head"):
        params = simulator.params
        self.width = int(params.camera_width if width is None else width)
        self.height = int(params.camera_height if height is None else height)
        if not (np.isfinite(depth_noise) and depth_noise >= 0.0):
            raise ParameterError(f"SimCamera: depth_noise must be finite and >= 0 m, got {depth_noise!r}")
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise ParameterError(f"SimCamera: seed must be a non-negative integer, got {seed!r}")
        self.simulator = simulator
        self.camera = camera
        self.depth_noise = float(depth_noise)
        self.seed = int(seed)
        self.captures = 0  #: frames captured so far
        self._renderer = Renderer(simulator, self.width, self.height)
        k = camera_intrinsics(self.width, self.height, params.camera_fovy)
        self._intrinsics = (k.fx, k.fy, k.cx, k.cy)
        self._pose = None
        self._frame = None

    @property
    def intrinsics(self) -> tuple:
        """(fx, fy, cx, cy) [px]."""
        return self._intrinsics

    def capture(self) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (H, W, 3) uint8, depth (H, W) float32 [m]) of the simulator's current state."""
        from .perception import pose_of
        from .vision import pose_matrix

        frame = self._renderer.render(self.simulator, self.camera)
        if self.depth_noise > 0:
            frame.add_depth_noise(self.depth_noise, self.seed * 1000 + self.captures)
        self.captures += 1
        base_T_camera = np.linalg.inv(pose_matrix(self.simulator.base_pose())) @ pose_matrix(frame.camera_pose)
        self._pose = pose_of(base_T_camera)
        i = frame.intrinsics
        self._intrinsics = (i.fx, i.fy, i.cx, i.cy)
        self._frame = frame  # rgb and depth are views of its buffers
        return frame.rgb, frame.depth

    def pose(self) -> np.ndarray:
        """(7,) the camera pose in the robot base frame at the last capture."""
        if self._pose is None:
            raise ParameterError("SimCamera.pose(): no frame captured yet (call capture() first)")
        return self._pose


def grasp_and_lift_plan(simulator, arc_length: float | None = None, lift: float = 0.06, duration: float = 2.0):
    """A short TaskPlan on `simulator`'s current state (examples, tests, benchmarks): the left arm
    grasps the tube at the marker nearest `arc_length` (default: the middle of the tube), fingers
    down, lifts it by `lift` [m] over `duration` [s] as a haptic reference, and goes back to rest;
    the right arm rests. The grasp pose is the true tube axis point GRASP_OFFSET behind the pad
    centre (dlomimic.perception)."""
    from ._core import GraspSpec, IdleSpec, ManipulateSpec, TaskPlan, Trajectory
    from .perception import GRASP_OFFSET
    from .vision import pose_matrix

    c = simulator.tube_centerline()
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
    target = s[-1] / 2 if arc_length is None else arc_length
    arc = min(simulator.params.markers, key=lambda m: abs(m.arc_length - target)).arc_length
    T = np.linalg.inv(pose_matrix(simulator.base_pose()))
    p = T[:3, :3] @ np.array([np.interp(arc, s, c[:, i]) for i in range(3)]) + T[:3, 3]
    grasp = np.r_[p + [0.0, 0.0, GRASP_OFFSET], 0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0]
    n = int(round(duration / simulator.timestep)) + 1
    poses = np.tile(grasp, (n, 1))
    poses[:, 2] += np.linspace(0.0, lift, n)
    plan = TaskPlan()
    chunk = plan.add_chunk(Trajectory(poses, np.zeros((n, 6)), simulator.timestep))
    rest = [IdleSpec(rest=simulator.ee_pose(arm)) for arm in ("left", "right")]
    plan.add_step(1.0, 2.0, GraspSpec(grasp_pose=grasp, arc_length=arc), rest[1])
    plan.add_step(2.0, 2.0 + duration, ManipulateSpec(chunk=chunk), rest[1])
    plan.add_step(2.0 + duration, 3.0 + duration, rest[0], rest[1])
    return plan


def facts_to_dict(facts: SceneFacts) -> dict:
    """A JSON-able dict of SceneFacts (lengths [m], masses [kg], poses (7,) lists)."""
    cam = facts.camera
    return {
        "timestep": facts.timestep,
        "tube": {
            "length": facts.tube_length,
            "radius": facts.tube_radius,
            "mass": facts.tube_mass,
            "segments": facts.tube_segments,
            "bending_stiffness_EI": facts.tube_bending_stiffness,
            "joint_damping": facts.tube_joint_damping,
            "marker_arc_lengths": list(facts.marker_arc_lengths),
        },
        "constraints": [
            {
                "name": c.name,
                "wall_length": c.wall_length,
                "wall_height": c.wall_height,
                "wall_gap": c.wall_gap,
                "pose_world": [float(v) for v in c.pose_world],
                "pose_base": [float(v) for v in c.pose_base],
            }
            for c in facts.constraints
        ],
        "arms": {"left": {"dof": facts.arm_dof[0]}, "right": {"dof": facts.arm_dof[1]}},
        "camera": {
            "name": "head",
            "width": cam.width,
            "height": cam.height,
            "fovy_deg": cam.fovy,
            "fx": cam.fx,
            "fy": cam.fy,
            "cx": cam.cx,
            "cy": cam.cy,
        },
    }


__all__ = [
    "ARM_JOINT_LIMITS",
    "ARM_JOINT_TORQUE_LIMITS",
    "ARM_JOINT_VELOCITY_LIMITS",
    "CameraIntrinsics",
    "ConstraintFacts",
    "ConstraintPlacement",
    "KeyEvent",
    "Renderer",
    "RgbdFrame",
    "SceneFacts",
    "SceneParams",
    "SimState",
    "Simulator",
    "TubeMarker",
    "HandParams",
    "TeleopSession",
    "SimCamera",
    "CartesianControllerParams",
    "SimRobot",
    "VIEWER_CONTROLS",
    "Viewer",
    "camera_intrinsics",
    "enable_stage_timers",
    "facts_to_dict",
    "grasp_and_lift_plan",
    "generate_mjcf",
    "home_posture",
]
