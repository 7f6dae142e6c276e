"""The simulated RGB-D camera (dlomimic.simulation.SimCamera): the default camera's images are those of
the camera before its sensor faults existed (hashes taken on that code), and each fault option
changes the depth image as its docstring says."""
import hashlib

import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim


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


@pytest.fixture(scope="module")
def clean(simulator):
    rgb, depth = sim.SimCamera(simulator).capture()
    return rgb.copy(), depth.astype(np.float64)


def capture(simulator, **options):
    rgb, depth = sim.SimCamera(simulator, seed=5, **options).capture()
    return rgb.copy(), depth.astype(np.float64)


def test_noise_grows_with_distance_as_a_plus_b_z_squared(simulator, clean):
    a, b, z0 = 0.001, 0.004, 0.3
    rgb, depth = capture(simulator, depth_noise=a, noise_growth=b, noise_origin=z0)
    np.testing.assert_array_equal(rgb, clean[0])  # the colour image has no depth fault
    error = depth - clean[1]
    # In bands of true depth, the error's std is sigma(z) = a + b (z - z0)^2 within 5 % (each band
    # holds thousands of pixels: the std's own sampling error is below 2 %), and its mean is ~0.
    bands = np.quantile(clean[1], np.linspace(0.0, 0.9, 6))
    for lo, hi in zip(bands[:-1], bands[1:]):
        inside = (clean[1] >= lo) & (clean[1] < hi)
        assert inside.sum() > 5000
        expected = np.sqrt(np.mean((a + b * (clean[1][inside] - z0) ** 2) ** 2))
        assert abs(error[inside].std() / expected - 1.0) < 0.05, (lo, hi)
        assert abs(error[inside].mean()) < 0.1 * expected
    # Seeded per capture: the same seed and capture index draw the same noise, the next capture new.
    camera = sim.SimCamera(simulator, seed=5, depth_noise=a, noise_growth=b, noise_origin=z0)
    np.testing.assert_array_equal(camera.capture()[1], depth.astype(np.float32))
    assert not np.array_equal(camera.capture()[1], depth.astype(np.float32))


@pytest.mark.parametrize("hole_value", [0.0, "nan"])
def test_holes_drop_the_given_fraction_of_pixels(simulator, clean, hole_value):
    _, depth = capture(simulator, hole_fraction=0.2, hole_value=hole_value)
    holes = np.isnan(depth) if hole_value == "nan" else depth == 0.0
    assert abs(holes.mean() - 0.2) < 0.005  # 307200 independent draws: std 0.0007
    np.testing.assert_array_equal(depth[~holes], clean[1][~holes])  # the others are untouched


def test_depth_quantisation_rounds_to_multiples_of_the_step(simulator, clean):
    step = 0.004
    _, depth = capture(simulator, depth_step=step)
    k = depth / step
    np.testing.assert_allclose(k, np.round(k), atol=1e-3)  # float32 storage
    assert np.max(np.abs(depth - clean[1])) <= 0.5 * step + 1e-5
    assert len(np.unique(np.round(k))) < len(np.unique(clean[1]))


def test_disparity_quantisation_rounds_the_inverse_depth(simulator, clean):
    step = sim.SENSOR_PRESETS["kinect_v1"]["disparity_step"]
    _, depth = capture(simulator, disparity_step=step)
    k = (1.0 / depth) / step
    np.testing.assert_allclose(k, np.round(k), atol=1e-3)
    # The step in depth grows as z^2 step: half of it bounds the rounding error at every pixel.
    z = clean[1]
    assert np.all(np.abs(depth - z) <= 0.5 * step * z ** 2 * 1.01 + 1e-5)
    assert np.max(np.abs(depth - z)[z > 1.5]) > np.max(np.abs(depth - z)[z < 1.2])


def test_misregistration_shifts_depth_against_colour(simulator, clean):
    du, dv = 3, -2
    rgb, depth = capture(simulator, depth_shift=(du, dv))
    np.testing.assert_array_equal(rgb, clean[0])
    h, w = depth.shape
    np.testing.assert_array_equal(depth[0:h - 2, 3:w], clean[1][2:h, 0:w - 3])  # depth'[v, u] = depth[v - dv, u - du]
    assert np.all(depth[:, :3] == 0.0) and np.all(depth[h - 2:, :] == 0.0)  # the uncovered border: holes


def test_the_kinect_preset_is_its_published_figures(simulator, clean):
    camera = sim.SimCamera(simulator, sensor="kinect_v1", seed=2)
    assert (camera.depth_noise, camera.noise_growth, camera.noise_origin) == (0.0012, 0.0019, 0.4)
    assert camera.disparity_step == pytest.approx(0.125 / (580 * 0.075))
    assert sim.SimCamera(simulator, sensor="kinect_v1", depth_noise=0.0).depth_noise == 0.0  # explicit wins
    _, depth = camera.capture()
    error = depth.astype(np.float64) - clean[1]
    z = clean[1]
    # Noise of std sigma(z) plus the disparity rounding (uniform, of variance step_z^2 / 12).
    sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
    expected = np.sqrt(np.mean(sigma ** 2 + (camera.disparity_step * z ** 2) ** 2 / 12))
    assert abs(error.std() / expected - 1.0) < 0.1


def test_bad_fault_options(simulator):
    with pytest.raises(dlomimic.ParameterError, match="SimCamera: sensor must be one of kinect_v1, got 'd435'"):
        sim.SimCamera(simulator, sensor="d435")
    with pytest.raises(dlomimic.ParameterError, match=r"SimCamera: hole_fraction must be finite and in \[0, 1\), got 1.0"):
        sim.SimCamera(simulator, hole_fraction=1.0)
    with pytest.raises(dlomimic.ParameterError, match="SimCamera: noise_growth must be finite and >= 0 1/m, got -1"):
        sim.SimCamera(simulator, noise_growth=-1)
    with pytest.raises(dlomimic.ParameterError, match="depth_step and disparity_step are two quantisations"):
        sim.SimCamera(simulator, depth_step=0.001, disparity_step=0.001)
    with pytest.raises(dlomimic.ParameterError, match=r"depth_shift must be two integers \(du, dv\) \[px\], got \(1.5, 0\)"):
        sim.SimCamera(simulator, depth_shift=(1.5, 0))
    with pytest.raises(dlomimic.ParameterError, match="hole_value must be 0.0 or 'nan', got -1"):
        sim.SimCamera(simulator, hole_value=-1)
