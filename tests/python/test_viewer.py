"""`dlomimic view` under a virtual display (xvfb-run): the window opens, simulates, and its screenshot
shows the scene (the brown table top and the orange arms), not a blank frame."""
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

XVFB = shutil.which("xvfb-run")
needs_xvfb = pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian package xvfb)")


def run_under_xvfb(args, timeout=180):
    return subprocess.run([XVFB, "-a", *args], capture_output=True, text=True, timeout=timeout)


def hue_fraction(rgb, rgb_colour, tolerance=6):
    """Fraction of the pixels whose hue is that of rgb_colour (saturated, not dark)."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).astype(int)
    target = cv2.cvtColor(np.uint8([[np.round(np.array(rgb_colour) * 255)]]), cv2.COLOR_RGB2HSV)[0, 0]
    distance = np.abs(hsv[..., 0] - int(target[0]))
    distance = np.minimum(distance, 180 - distance)
    return float(((distance <= tolerance) & (hsv[..., 1] > 60) & (hsv[..., 2] > 40)).mean())


@needs_xvfb
def test_view_saves_a_screenshot_of_the_scene(tmp_path):
    out = tmp_path / "view.png"
    result = run_under_xvfb([sys.executable, "-m", "dlomimic.cli", "view", "--seconds", "1.5",
                             "--screenshot", str(out), "--width", "480", "--height", "360"])
    assert result.returncode == 0, result.stderr
    assert "real-time factor" in result.stdout
    rgb = cv2.imread(str(out))[:, :, ::-1]
    assert rgb.shape == (360, 480, 3)
    assert rgb.std() > 20  # not blank
    assert hue_fraction(rgb, (0.55, 0.4, 0.25)) > 0.02  # the table top
    assert hue_fraction(rgb, (0.9, 0.5, 0.1)) > 0.002  # the arms


@needs_xvfb
def test_viewer_api_overlay_arrow_keys_and_camera(tmp_path):
    script = r"""
import numpy as np
from dlomimic import ParameterError, simulation as sim
s = sim.Simulator()
v = sim.Viewer(s, 320, 240, "test", 2)
v.set_overlay("hello")
plain = v.read_pixels()
v.add_arrow([0.0, -0.6, 0.8], [0.0, 0.6, 0.8], 0.05, [0.0, 0.0, 1.0, 1.0])
v.add_arrow([0.0, 0.0, 0.8], [0.0, 0.0, 1.6], 0.05, [0.0, 0.0, 1.0, 1.0])
try:
    v.add_arrow([0, 0, 0], [0, 0, 1], 0.01, [1, 0, 0, 1])
except ParameterError as e:
    print("FULL", e)
arrow = v.read_pixels()
blue = lambda img: int(((img[..., 2] > 150) & (img[..., 0] < 60) & (img[..., 1] < 60)).sum())
print("BLUE", blue(plain), blue(arrow))
v.set_camera("head")
try:
    v.set_camera("nope")
except ParameterError as e:
    print("CAMERA", e)
assert v.render() and v.is_open() and v.poll_keys() == [] and not v.paused
v.close()
assert not v.is_open()
try:
    s.render_rgbd("head")
except Exception as e:
    print("PLATFORM", type(e).__name__, e)
"""
    result = run_under_xvfb([sys.executable, "-c", script])
    assert result.returncode == 0, result.stderr
    lines = dict(line.split(" ", 1) for line in result.stdout.strip().splitlines())
    assert lines["FULL"] == "Viewer::add_arrow: the extra-geom capacity (max_user_geoms=2) is full; call clear_geoms()"
    plain_blue, arrow_blue = map(int, lines["BLUE"].split())
    assert arrow_blue > plain_blue + 100
    assert lines["CAMERA"] == "unknown camera 'nope'; valid cameras: 'overview', 'head'"
    assert lines["PLATFORM"].startswith("Error this process already renders with OpenGL platform 'glfw' and cannot also use 'osmesa'")


def test_view_help_lists_the_controls():
    result = subprocess.run([sys.executable, "-m", "dlomimic.cli", "view", "--help"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0
    for text in ("--seconds", "--screenshot", "left drag rotate", "Space  pause/resume", "Esc    close the window"):
        assert text in result.stdout
