"""The simulated RGB-D camera (dlomimic.sim.SimCamera): the default camera's images are those of
the camera before its sensor faults existed (hashes taken on that code), and each fault option
changes the depth image as its docstring says."""
import hashlib

import numpy as np
import pytest

import dlomimic
from dlomimic import sim


def sha(array) -> str:
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


@pytest.fixture(scope="module")
def simulator():
    s = sim.Simulator()
    s.reset()
    return s


# SHA-256 of (rgb, depth) of the default scene at reset, rendered by SimCamera on main c2326cd
# (before the fault options): the noise-free default camera, capture 1 of depth_noise=0.002 seed 3
# (the renderer's Gaussian noise), and a 160x120 camera with 4 mm noise, seed 1.
BEFORE = {
    "default": ("db11a43e06ce326074ff24922995f7646f6df077108c10931b3f457969af6ff6",
                "5af9e690ecb924de2460e6ed1d61863d7a570f03507be4378e75b3d5ae436c86"),
    "noise_2mm_seed3_capture1": ("db11a43e06ce326074ff24922995f7646f6df077108c10931b3f457969af6ff6",
                                 "9b0f01a224b15003df9b9070347df7115c09879a81763002ec8b3e4b0b28c62d"),
    "160x120_noise_4mm_seed1": ("250291d9c7c725297bd7229add2030add3cffb145c7469a1b20be69a9f200c59",
                                "3d2ba39b855de1141f5be03c851cb2d6575f6f73d77362651669c1f51854a1a5"),
}


def test_the_default_camera_is_unchanged(simulator):
    rgb, depth = sim.SimCamera(simulator).capture()
    assert (sha(rgb), sha(depth)) == BEFORE["default"]
    camera = sim.SimCamera(simulator, depth_noise=0.002, seed=3)
    camera.capture()
    rgb, depth = camera.capture()
    assert (sha(rgb), sha(depth)) == BEFORE["noise_2mm_seed3_capture1"]
    rgb, depth = sim.SimCamera(simulator, 160, 120, depth_noise=0.004, seed=1).capture()
    assert (sha(rgb), sha(depth)) == BEFORE["160x120_noise_4mm_seed1"]
