"""The head camera's faults as an execution option (`PerturbationModel.depth_noise` and `.sensor`,
a trial's `depth_noise` and `sensor`, `--depth-noise` / `--sensor`): the drawn perturbation says
which camera ran, the execution's camera is that sensor, and a trial's key has the camera only
when it is not the default (2 mm of Gaussian noise), so every committed trial line keeps its key."""
from __future__ import annotations

import json

import numpy as np
import pytest

import dlomimic
from dlomimic.execution import simulated as execution
from dlomimic.experiments.trials import TrialOptions, TrialSpec
from dlomimic.execution.perturbation import DEPTH_NOISE, PerturbationModel
from dlomimic.simulation.simulator import SENSOR_PRESETS


def test_the_default_camera_is_two_millimetres_of_gaussian_noise():
    drawn = PerturbationModel().draw(4)
    assert (drawn.depth_noise, drawn.sensor) == (DEPTH_NOISE, None) == (0.002, None)
    assert PerturbationModel(depth_noise=0.004).draw(4).depth_noise == 0.004


def test_a_sensor_brings_its_own_noise_and_leaves_the_base_error_alone():
    plain, kinect = PerturbationModel().draw(7), PerturbationModel(sensor="kinect_v1").draw(7)
    assert kinect.sensor == "kinect_v1" and kinect.depth_noise == SENSOR_PRESETS["kinect_v1"]["depth_noise"]
    assert (kinect.dx, kinect.dy, kinect.dyaw) == (plain.dx, plain.dy, plain.dyaw)


@pytest.mark.parametrize("fields, message", [
    ({"sensor": "kinect_v1", "depth_noise": 0.001}, r"^PerturbationModel: give depth_noise or sensor, not both"),
    ({"sensor": "eye"}, r"^PerturbationModel.sensor must be one of kinect_v1 or None; got 'eye'$"),
    ({"depth_noise": -0.001}, r"^PerturbationModel.depth_noise must be finite and >= 0"),
])
def test_a_bad_camera_is_refused_by_name(fields, message):
    with pytest.raises(dlomimic.ParameterError, match=message):
        PerturbationModel(**fields)
    with pytest.raises(dlomimic.ParameterError, match=message):
        TrialSpec.from_dict(dict(demo="d.h5", condition="normal", seed=0, **fields))


def test_the_key_has_the_camera_only_when_it_is_not_the_default():
    plain = TrialSpec(demo="d.h5", condition="replay", seed=3, demo_sha256="0" * 64)
    assert TrialSpec(demo="d.h5", condition="replay", seed=3, demo_sha256="0" * 64, options=TrialOptions(perturbation=PerturbationModel(depth_noise=0.002))).key == plain.key
    for fields in ({"depth_noise": 0.0}, {"depth_noise": 0.004}, {"sensor": "kinect_v1"}):
        spec = TrialSpec(demo="d.h5", condition="replay", seed=3, demo_sha256="0" * 64,
                         options=TrialOptions(perturbation=PerturbationModel(**fields)))
        assert json.loads(spec.key) == json.loads(plain.key) | fields
        drawn = spec.perturbation_model().draw(3)
        assert drawn.sensor == fields.get("sensor") and (
            "depth_noise" not in fields or drawn.depth_noise == fields["depth_noise"])


def test_the_execution_looks_through_the_sensor(demo_path, monkeypatch):
    """The locator's camera is the sensor: every depth it reads lies on the sensor's disparity grid
    (1/z a multiple of the step), which Gaussian noise never gives."""
    cameras = []

    class Recorded(dlomimic.simulation.SimCamera):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            cameras.append(self)

        def capture(self):
            frame = super().capture()
            self.depth = np.array(frame[1], float)  # (rgb, depth)
            return frame

    monkeypatch.setattr(execution._sim, "SimCamera", Recorded)
    result = dlomimic.execute(demo_path, "normal", seed=0, perturbation=PerturbationModel(sensor="kinect_v1"),
                              run=dlomimic.RunOptions(timeout=8.0))
    assert result.perturbation["sensor"] == "kinect_v1" and result.grasps, result.message
    assert "sensor" not in PerturbationModel().draw(0).to_dict()  # a Gaussian camera's result reads as before
    (camera,) = cameras
    assert camera.sensor == "kinect_v1" and camera.captures >= 1
    valid = camera.depth[np.isfinite(camera.depth) & (camera.depth > 0)]
    steps = (1.0 / valid) / SENSOR_PRESETS["kinect_v1"]["disparity_step"]
    assert valid.size > 1000 and np.max(np.abs(steps - np.round(steps))) < 1e-3
