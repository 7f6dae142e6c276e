"""The simulated side: the paper's testbed in MuJoCo 2.2 and what runs on it.

- `simulator`: the compiled simulator's types (`Simulator`, `SceneParams`, `SimRobot`, the
  renderer and viewer, the teleoperation loop) and `SimCamera`, the simulated head camera;
- `scene`: scene files and the execution's scene overrides; `sensors`: the depth-sensor models
  (a table: the error model reads it without loading the simulator);
- `operator`: the virtual operator that records a demonstration; `teleop`: a human at the
  keyboard or a SpaceMouse; `replay`: the open-loop replay of a demonstration;
- `view` and `render`: the interactive viewer and stills and videos of a recording.

The names load on first use (PEP 562): `dlomimic.simulation.Simulator` loads the simulator,
`import dlomimic.simulation.sensors` does not.
"""
from .._lazy import lazy_attributes

_SIMULATOR = ("ARM_JOINT_LIMITS", "ARM_JOINT_TORQUE_LIMITS", "ARM_JOINT_VELOCITY_LIMITS", "CONSTRAINT_LAYOUTS",
              "CameraIntrinsics", "CartesianControllerParams", "ConstraintFacts", "ConstraintPlacement", "HOLE_VALUES",
              "HandParams", "KeyEvent", "Renderer", "RgbdFrame", "SceneFacts", "SceneParams", "SimCamera", "SimRobot",
              "SimState", "Simulator", "TeleopSession", "TubeMarker", "VIEWER_CONTROLS", "Viewer", "camera_intrinsics",
              "constraint_layout", "enable_stage_timers", "facts_to_dict", "generate_mjcf", "grasp_and_lift_plan",
              "home_posture")
_LAZY = dict.fromkeys(_SIMULATOR, "simulator") | {
    "SENSOR_PRESETS": "sensors",
    "LAYOUTS": "scene",
    "execution_scene": "scene",
    "scene_params": "scene",
    "record_demonstration": "operator",
    "VirtualOperator": "operator",
    "OperatorParams": "operator",
    "replay_demonstration": "replay",
    "render_frame": "render",
    "render_clip": "render",
    "teleoperate": "teleop",
    "view": "view",
}

__all__ = sorted(_LAZY)

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)
