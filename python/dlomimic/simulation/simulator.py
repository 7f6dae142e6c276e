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
- `SimCamera(simulator, width, height, depth_noise, seed, sensor=..., ...)`: the head camera as a
  `dlomimic.perception.Camera` (for `VisionLocator`), with an RGB-D sensor's depth faults (noise
  growing with distance, quantisation, colour-depth misregistration, holes; `SENSOR_PRESETS`).
"""
from __future__ import annotations

import numpy as np

from .._core import ParameterError
from .._core import sim as _sim
from .sensors import SENSOR_PRESETS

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
# limits=dlomimic.core.SafetyLimits(), control=CartesianControllerParams(), testbed_noise=TESTBED_NOISE, seed=0)`.
CartesianControllerParams = _sim.CartesianControllerParams
class SimRobot(_sim.SimRobot):
    """The simulated robot (C++ `sim::SimRobot`, a `dlomimic.RobotInterface`), with the hook
    `run_plan` asks every robot for: a recorded session also keeps the simulator's state for
    `dlomimic.simulation.render` (`dlomimic.recording.state.SimulatorStateLog`)."""

    def session_hooks(self) -> tuple:
        from ..recording.state import SimulatorStateLog

        return (SimulatorStateLog(self.simulator),)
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


#: Values a hole (a pixel without a depth reading) takes in `SimCamera(hole_value=...)`.
HOLE_VALUES = (0.0, "nan")


class SimCamera:
    """A camera of the simulator as a `dlomimic.perception.Camera`: ``capture()`` renders RGB-D of the
    current state (``width`` x ``height`` px, default the scene's camera size); ``pose()`` is the
    camera pose in the robot base frame at the last capture (the head camera is on the robot, its
    pose is known exactly), in MuJoCo's optical frame convention (``optical_frame = "opengl"``:
    x right, y up, looking along -z).

    The depth image's faults, each seeded per capture (capture k of seed s draws from s and k, so a
    session's frames are reproducible), applied in this order:

    - noise: Gaussian of std sigma(z) = ``depth_noise`` + ``noise_growth`` (z - ``noise_origin``)^2
      [m] at the true depth z [m] (noise_growth in 1/m). With ``noise_growth`` = 0 and no other
      fault, the noise is the renderer's own (`RgbdFrame.add_depth_noise`, seed s * 1000 + k), so
      the images are those of the plain Gaussian camera, bit for bit;
    - quantisation: ``depth_step`` [m] rounds z to a multiple of it (time-of-flight sensors), or
      ``disparity_step`` [1/m] rounds 1/z to a multiple of it (structured light and stereo: the
      step in z grows as z^2 disparity_step);
    - misregistration: ``depth_shift`` = (du, dv) [px] moves the depth image against the colour
      image: depth'[v, u] = depth[v - dv, u - du]; the uncovered border is a hole;
    - holes: ``hole_fraction`` of the pixels, drawn independently, read ``hole_value`` (0.0 or
      "nan", what drivers report for no reading).

    ``sensor``: a name of `SENSOR_PRESETS` whose values are the defaults of those options (an
    option given explicitly wins)."""

    optical_frame = "opengl"

    def __init__(self, simulator, width: int | None = None, height: int | None = None,
                 depth_noise: float | None = None, seed: int = 0, *, camera: str = "head",
                 sensor: str | None = None, noise_growth: float | None = None, noise_origin: float | None = None,
                 depth_step: float | None = None, disparity_step: float | None = None,
                 depth_shift: tuple[int, int] | None = None, hole_fraction: float | None = None,
                 hole_value: float | str | None = None):
        params = simulator.params
        self.width = int(params.camera_width if width is None else width)
        self.height = int(params.camera_height if height is None else height)
        if sensor is not None and sensor not in SENSOR_PRESETS:
            raise ParameterError(f"SimCamera: sensor must be one of {', '.join(SENSOR_PRESETS)}, got {sensor!r}")
        preset = SENSOR_PRESETS.get(sensor, {})
        given = {"depth_noise": depth_noise, "noise_growth": noise_growth, "noise_origin": noise_origin,
                 "depth_step": depth_step, "disparity_step": disparity_step, "hole_fraction": hole_fraction}
        values = {key: float(value if value is not None else preset.get(key, 0.0)) for key, value in given.items()}
        for key, value in values.items():
            if not (np.isfinite(value) and value >= 0.0) or (key == "hole_fraction" and value >= 1.0):
                unit = {"noise_growth": "1/m", "disparity_step": "1/m", "hole_fraction": ""}.get(key, "m")
                bound = "in [0, 1)" if key == "hole_fraction" else f">= 0 {unit}".rstrip()
                raise ParameterError(f"SimCamera: {key} must be finite and {bound}, got {given[key]!r}")
        if values["depth_step"] > 0 and values["disparity_step"] > 0:
            raise ParameterError("SimCamera: depth_step and disparity_step are two quantisations; give one")
        shift = tuple(preset.get("depth_shift", (0, 0)) if depth_shift is None else depth_shift)
        if len(shift) != 2 or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in shift):
            raise ParameterError(f"SimCamera: depth_shift must be two integers (du, dv) [px], got {depth_shift!r}")
        hole = preset.get("hole_value", 0.0) if hole_value is None else hole_value
        if not (hole == "nan" or (isinstance(hole, (int, float)) and (hole == 0.0 or np.isnan(hole)))):
            raise ParameterError(f"SimCamera: hole_value must be 0.0 or 'nan', got {hole_value!r}")
        if not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise ParameterError(f"SimCamera: seed must be a non-negative integer, got {seed!r}")
        self.simulator = simulator
        self.camera = camera
        self.sensor = sensor
        self.depth_noise = values["depth_noise"]
        self.noise_growth = values["noise_growth"]
        self.noise_origin = values["noise_origin"]
        self.depth_step = values["depth_step"]
        self.disparity_step = values["disparity_step"]
        self.depth_shift = (int(shift[0]), int(shift[1]))
        self.hole_fraction = values["hole_fraction"]
        self.hole_value = float("nan") if hole == "nan" else float(hole)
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

    def _faulty(self) -> bool:
        """Whether a fault beyond the renderer's constant-sigma noise is on."""
        return bool(self.noise_growth > 0 or self.depth_step > 0 or self.disparity_step > 0
                    or self.depth_shift != (0, 0) or self.hole_fraction > 0)

    def _apply_faults(self, depth: np.ndarray, capture: int) -> None:
        """The faults of the class docstring, in place on the frame's depth (H, W) float32."""
        rng = np.random.default_rng((self.seed, capture))
        z = depth.astype(np.float64)
        sigma = self.depth_noise + self.noise_growth * (z - self.noise_origin) ** 2
        if np.any(sigma > 0):
            z = z + sigma * rng.standard_normal(z.shape)
        if self.depth_step > 0:
            z = np.round(z / self.depth_step) * self.depth_step
        if self.disparity_step > 0:
            with np.errstate(divide="ignore"):
                levels = np.round((1.0 / z) / self.disparity_step)
                z = np.where(levels > 0, 1.0 / (np.maximum(levels, 1.0) * self.disparity_step), self.hole_value)
        du, dv = self.depth_shift
        if (du, dv) != (0, 0):
            shifted = np.full_like(z, self.hole_value)
            h, w = z.shape
            shifted[max(dv, 0):h + min(dv, 0), max(du, 0):w + min(du, 0)] = \
                z[max(-dv, 0):h + min(-dv, 0), max(-du, 0):w + min(-du, 0)]
            z = shifted
        if self.hole_fraction > 0:
            z[rng.random(z.shape) < self.hole_fraction] = self.hole_value
        depth[...] = z.astype(np.float32)

    def capture(self) -> tuple[np.ndarray, np.ndarray]:
        """(rgb (H, W, 3) uint8, depth (H, W) float32 [m]) of the simulator's current state."""
        from ..perception import pose_of
        from ..so3 import pose_matrix

        frame = self._renderer.render(self.simulator, self.camera)
        if self._faulty():
            self._apply_faults(frame.depth, self.captures)
        elif self.depth_noise > 0:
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
    from .._core import GraspSpec, IdleSpec, ManipulateSpec, TaskPlan, Trajectory
    from ..perception import GRASP_OFFSET
    from ..so3 import pose_matrix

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
    "SENSOR_PRESETS",
    "HOLE_VALUES",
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
