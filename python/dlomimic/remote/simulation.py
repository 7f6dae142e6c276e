"""The simulated robot of a demonstration's scene behind the robot protocol (`dlomimic robot
serve`), and what a client needs to run that demonstration's plan on it.

The server's set-up is `dlomimic.execute`'s: the demonstration's scene, the robot base perturbed by
`perturbation.draw(seed)` (Sec. IV-B), the simulated robot with the drawn testbed tracking error,
the head camera with the drawn depth noise (or `depth_noise`), the simulator's constraint check
as the judge. The client knows none of the perturbation: it sees the robot and the camera only.
"""
from __future__ import annotations

import copy
import logging

from .._core import ParameterError, TaskRunnerParams
from ..execution.perturbation import PerturbationModel

__all__ = ["simulated_server", "client_params", "scene_demonstration"]

log = logging.getLogger(__name__)


def _scene(demo):
    from ..simulation import simulator as sim

    return sim.SceneParams.from_dict(demo.scene) if demo.scene else sim.SceneParams()


def simulated_server(demo, address: str, *, perturbation: PerturbationModel | None = None, seed: int = 0,
                     hold_timeout_s: float | None = None):
    """A `RobotServer` (bound at `address`) over the simulated robot in `demo`'s scene (a
    Demonstration), perturbed like `dlomimic.execute(demo, seed=seed, perturbation=...)`; also
    returns the drawn `Perturbation` (its camera: the model's depth noise or sensor)."""
    from ..simulation import simulator as sim
    from .server import DEFAULT_HOLD_TIMEOUT, RobotServer

    model = perturbation if perturbation is not None else PerturbationModel()
    if not isinstance(model, PerturbationModel):
        raise ParameterError(f"simulated_server: perturbation must be a PerturbationModel, got {type(model).__name__}")
    drawn = model.draw(seed)
    scene = _scene(demo)
    simulator = sim.Simulator(scene)
    simulator.set_base_offset(drawn.dx, drawn.dy, drawn.dyaw)
    simulator.reset()
    robot = sim.SimRobot(simulator, testbed_noise=drawn.tracking_error, seed=drawn.seed)
    camera = drawn.head_camera(simulator)
    server = RobotServer(robot, address, camera=camera, judge=simulator.constraint_status, lockstep=True,
                         hold_timeout_s=DEFAULT_HOLD_TIMEOUT if hold_timeout_s is None else hold_timeout_s)
    server.simulator = simulator  # kept alive with the server (the robot and the camera refer to it)
    return server, drawn


def client_params(demo, params: TaskRunnerParams | None = None) -> TaskRunnerParams:
    """TaskRunnerParams for running `demo`'s plan on a remote robot: the time limit
    `dlomimic.execute` uses (2.5 x the demonstration + 60 s). The grip check's tube diameter and the
    recorded base pose come from the plan's scene (`run_plan`)."""
    rp = copy.copy(params) if params is not None else TaskRunnerParams()
    rp.timeout = 2.5 * float(demo.t[-1] - demo.t[0]) + 60.0
    return rp


def scene_demonstration(path, scene=None):
    """Writes a two-sample Demonstration whose only use is its scene (default SceneParams) to
    `path`, for serving a scene without a recorded demonstration (tests, `bench remote`); returns
    the loaded Demonstration."""
    import numpy as np

    from ..simulation import simulator as sim
    from ..recording.demonstration import Demonstration

    scene = sim.SceneParams() if scene is None else scene
    pose = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (2, 1))
    arm = {"pose": pose, "wrench": np.zeros((2, 6)), "gripper": np.full(2, 0.08), "gripper_command": np.zeros(2),
           "grasp_point": np.zeros(2), "joint_positions": np.zeros((2, 7))}
    demo = Demonstration.from_arrays(np.array([0.0, 0.001]), arm, arm, pose, pose, scene.to_dict())
    demo.save(path)
    return demo
