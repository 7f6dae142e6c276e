"""The uncertainty of an execution (paper Sec. IV-B): the error model and the errors it draws.

Sec. IV-B: "The accuracy of positioning is +-0.01 m for the position and +-0.001 rad for the
orientation. Furthermore, the tracking system has a variance of +-0.005 m." The head camera's
depth noise is not given in the paper (documented choice: 2 mm std, Kinect-like at about 1 m).

- `PerturbationModel`: HOW the errors are drawn (bounds, shape of the base error, on or off); a
  frozen value that `dlomimic.execute(..., perturbation=...)` takes;
- `Perturbation`: the errors of ONE execution, drawn from its seed (`PerturbationModel.draw`,
  `Perturbation.from_seed`); the same seed gives the same perturbation in every condition.

This module needs NumPy only: the experiments read the error model without loading the simulator.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .._core import ParameterError
from .._core import sim as _sim
from ..simulation.sensors import SENSOR_PRESETS

__all__ = ["BASE_POSITION_ERROR", "BASE_YAW_ERROR", "TRACKING_ERROR", "DEPTH_NOISE", "ERROR_DIRECTIONS", "camera_noise",
           "Perturbation", "PerturbationModel"]

BASE_POSITION_ERROR = 0.01  #: bound of the base position error, Sec. IV-B [m]
BASE_YAW_ERROR = 0.001  #: bound of the base yaw error, Sec. IV-B [rad]
#: bound of the testbed estimate's tracking error, Sec. IV-B [m] (the simulated robot's default)
TRACKING_ERROR = _sim.TESTBED_NOISE
#: Depth noise std of the head camera [m] (Kinect-like at ~1 m; the paper gives no figure).
DEPTH_NOISE = 0.002
#: Shapes of the base position error (`Perturbation.from_seed`); "box" is the paper's.
ERROR_DIRECTIONS = ("box", "radial", "x", "y", "x+", "x-")


def _check_bound(owner: str, name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not (
            math.isfinite(value) and value >= 0.0):
        raise ParameterError(f"{owner}.{name} must be finite and >= 0, got {value!r}")


def camera_noise(depth_noise, sensor, owner: str) -> float:
    """The depth noise std [m] at the sensor's origin: `depth_noise` (None: DEPTH_NOISE) without a
    sensor, the sensor preset's own with one. Both given, an unknown sensor or a bad noise raise
    ParameterError naming `owner`'s field."""
    if sensor is None:
        depth_noise = DEPTH_NOISE if depth_noise is None else depth_noise
        _check_bound(owner, "depth_noise", depth_noise)
        return float(depth_noise)
    if sensor not in SENSOR_PRESETS:
        raise ParameterError(f"{owner}.sensor must be one of {', '.join(SENSOR_PRESETS)} or None; got {sensor!r}")
    if depth_noise is not None:
        raise ParameterError(f"{owner}: give depth_noise or sensor, not both (the sensor {sensor!r} has its own "
                             f"noise model); got depth_noise={depth_noise!r}")
    return float(SENSOR_PRESETS[sensor]["depth_noise"])


def _check_direction(owner: str, direction) -> None:
    if direction not in ERROR_DIRECTIONS:
        raise ParameterError(f"{owner}.direction must be one of {', '.join(ERROR_DIRECTIONS)}; got {direction!r}")


@dataclass(frozen=True)
class Perturbation:
    """The uncertainty of one execution, all drawn from `seed`."""

    seed: int
    dx: float  #: base offset along world x [m]
    dy: float  #: base offset along world y [m]
    dyaw: float  #: base yaw offset [rad]
    tracking_error: float  #: bound of the testbed estimate error [m]
    depth_noise: float  #: std of the depth noise [m] (with a `sensor`: its noise at `noise_origin`)
    #: the head camera's depth-sensor model (a `dlomimic.simulation.SENSOR_PRESETS` name: noise growing
    #: with distance, quantisation); None: Gaussian noise of std `depth_noise` at every distance
    sensor: str | None = None

    @classmethod
    def from_seed(cls, seed: int, *, base_error: float | None = BASE_POSITION_ERROR,
                  yaw_error: float = BASE_YAW_ERROR, tracking_error: float = TRACKING_ERROR,
                  depth_noise: float | None = None, direction: str = "box",
                  sensor: str | None = None) -> "Perturbation":
        """The base offset (dx, dy) of bound `base_error` r, shaped by `direction` (ERROR_DIRECTIONS):

        - "box" (Sec. IV-B, the default): dx, dy ~ U(-r, r) independently;
        - "radial": |(dx, dy)| = r exactly, heading ~ U(0, 2 pi) (a robustness study's magnitude axis);
        - "x": dx = +-r, dy = 0: across the walls of the constraints (their gap is along x);
        - "y": dy = +-r, dx = 0: along the tube, parallel to the walls;
        - "x+" / "x-": dx = +r / -r, dy = 0: the base moved towards / away from the testbed (the
          robot faces world +x), for a study with the signs balanced by design;

        and dyaw ~ U(-yaw_error, yaw_error). The draws for "box" and dyaw come first from the seed's
        stream, so every direction sees the same dyaw and "box" is unchanged by the option.

        The camera: `depth_noise` [m] (None: DEPTH_NOISE) of Gaussian noise at every distance, or a
        depth-sensor model `sensor` (`dlomimic.simulation.SENSOR_PRESETS`) with the noise of its own, not
        both (ParameterError)."""
        base_error = BASE_POSITION_ERROR if base_error is None else base_error
        depth_noise = camera_noise(depth_noise, sensor, "Perturbation")
        for name, value in (("base_error", base_error), ("yaw_error", yaw_error),
                            ("tracking_error", tracking_error), ("depth_noise", depth_noise)):
            _check_bound("Perturbation", name, value)
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        _check_direction("Perturbation", direction)
        rng = np.random.default_rng(int(seed))
        dx, dy = rng.uniform(-base_error, base_error, size=2)
        dyaw = rng.uniform(-yaw_error, yaw_error)
        if direction == "radial":
            heading = rng.uniform(0.0, 2.0 * math.pi)
            dx, dy = base_error * math.cos(heading), base_error * math.sin(heading)
        elif direction in ("x", "y", "x+", "x-"):
            signed = base_error if rng.uniform() < 0.5 else -base_error  # drawn for "x+"/"x-" too: same stream
            if direction in ("x+", "x-"):
                signed = base_error if direction == "x+" else -base_error
            dx, dy = (0.0, signed) if direction == "y" else (signed, 0.0)
        return cls(int(seed), float(dx), float(dy), float(dyaw), float(tracking_error), float(depth_noise), sensor)

    def to_dict(self) -> dict:
        """Every field, JSON-able; `sensor` only when there is one (a result of the Gaussian camera
        reads as it did before sensors existed)."""
        fields = asdict(self)
        if fields["sensor"] is None:
            del fields["sensor"]
        return fields

    def head_camera(self, simulator):
        """The head camera of this execution: a `dlomimic.simulation.SimCamera` of the scene's size with
        this depth noise, or this sensor's model, seeded with this seed."""
        from ..simulation.simulator import SimCamera

        params = simulator.params
        noise = {"sensor": self.sensor} if self.sensor else {"depth_noise": self.depth_noise}
        return SimCamera(simulator, params.camera_width, params.camera_height, seed=self.seed, **noise)

    @classmethod
    def none(cls, seed: int = 0) -> "Perturbation":
        """No base offset, no tracking error, no depth noise."""
        return cls(int(seed), 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PerturbationModel:
    """How the uncertainty of an execution is drawn from its seed (Sec. IV-B; the defaults are the
    paper's). Invalid fields raise ParameterError naming the field."""

    enabled: bool = True  #: False: the demonstration's base pose, no noise (`Perturbation.none`)
    base_error: float = BASE_POSITION_ERROR  #: bound r of the base position error [m]
    direction: str = "box"  #: its shape, one of ERROR_DIRECTIONS (`Perturbation.from_seed`)
    yaw_error: float = BASE_YAW_ERROR  #: bound of the base yaw error [rad]
    tracking_error: float = TRACKING_ERROR  #: bound of the testbed estimate's error [m]
    #: std of the head camera's depth noise [m]; None: DEPTH_NOISE, or the sensor's own model
    depth_noise: float | None = None
    #: the head camera's depth-sensor model (a `dlomimic.simulation.SENSOR_PRESETS` name, e.g.
    #: "kinect_v1"); None: Gaussian noise of std `depth_noise` at every distance. Not with depth_noise.
    sensor: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ParameterError(f"PerturbationModel.enabled must be True or False, got {self.enabled!r}")
        for name in ("base_error", "yaw_error", "tracking_error"):
            _check_bound("PerturbationModel", name, getattr(self, name))
        camera_noise(self.depth_noise, self.sensor, "PerturbationModel")
        _check_direction("PerturbationModel", self.direction)

    def draw(self, seed: int) -> Perturbation:
        """The perturbation of the execution with `seed`."""
        if not self.enabled:
            return Perturbation.none(seed)
        return Perturbation.from_seed(seed, base_error=self.base_error, yaw_error=self.yaw_error,
                                      tracking_error=self.tracking_error, depth_noise=self.depth_noise,
                                      direction=self.direction, sensor=self.sensor)
