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
"""
from __future__ import annotations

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
# The autonomous execution (issue 5): TaskRunner on a SimRobot, the plan and primitive parameters.
GraspMotionParams = _sim.GraspMotionParams
IdleParams = _sim.IdleParams
MinJerkParams = _sim.MinJerkParams
PrimitiveSpec = _sim.PrimitiveSpec
SimExecution = _sim.SimExecution
SupportParams = _sim.SupportParams
TaskPlan = _sim.TaskPlan
TaskRunnerParams = _sim.TaskRunnerParams
TaskStep = _sim.TaskStep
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
    "GraspMotionParams",
    "IdleParams",
    "MinJerkParams",
    "PrimitiveSpec",
    "SimExecution",
    "SupportParams",
    "TaskPlan",
    "TaskRunnerParams",
    "TaskStep",
    "CartesianControllerParams",
    "SimRobot",
    "VIEWER_CONTROLS",
    "Viewer",
    "camera_intrinsics",
    "enable_stage_timers",
    "facts_to_dict",
    "generate_mjcf",
    "home_posture",
]
