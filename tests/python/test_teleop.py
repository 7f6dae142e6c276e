"""Bilateral coupling (dlomimic.core.BilateralCoupling) against a NumPy re-implementation and its
steady states, and the C++ teleoperation loop (dlomimic.simulation.TeleopSession)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic
from dlomimic.simulation import simulator as sim


def quat_wxyz(r: Rotation) -> np.ndarray:
    x, y, z, w = r.as_quat()
    return np.array([w, x, y, z])


class NumpyCoupling:
    """The equations of bilateral_coupling.hpp, written independently with SciPy rotations."""

    def __init__(self, p):
        self.p = p

    def reset(self, pose):
        self.x = np.array(pose[:3], float)
        w, x, y, z = pose[3:]
        self.q = Rotation.from_quat([x, y, z, w])
        self.v = np.zeros(3)
        self.w = np.zeros(3)
        self.e, self.ed, self.er, self.erd = (np.zeros(3) for _ in range(4))

    def step(self, fm, fs, dt):
        p = self.p
        f = np.asarray(fm) + np.asarray(fs)
        self.v = (p.mass * self.v + dt * f[:3]) / (p.mass + dt * p.damping)
        self.w = (p.inertia * self.w + dt * f[3:]) / (p.inertia + dt * p.rotational_damping)
        self.x = self.x + dt * self.v
        self.q = Rotation.from_rotvec(dt * self.w) * self.q
        self.ed = (p.slave_mass * self.ed + dt * (fs[:3] - p.slave_stiffness * self.e)) / (
            p.slave_mass + dt * p.slave_damping + dt * dt * p.slave_stiffness)
        self.e = self.e + dt * self.ed
        self.erd = (p.slave_inertia * self.erd + dt * (fs[3:] - p.slave_rotational_stiffness * self.er)) / (
            p.slave_inertia + dt * p.slave_rotational_damping + dt * dt * p.slave_rotational_stiffness)
        self.er = self.er + dt * self.erd
        slave_q = Rotation.from_rotvec(self.er) * self.q
        return np.concatenate([self.x + self.e, quat_wxyz(slave_q)]), np.concatenate([self.x, quat_wxyz(self.q)])


def same_rotation(a, b, atol):
    return min(np.abs(a - b).max(), np.abs(a + b).max()) < atol


def test_coupling_matches_numpy_reimplementation():
    params = dlomimic.core.BilateralCouplingParams(mass=2.0, damping=50.0, slave_stiffness=1500.0,
                                              slave_rotational_stiffness=15.0)
    start = np.concatenate([[0.4, -0.2, 0.9], quat_wxyz(Rotation.from_rotvec([0.2, -0.1, 0.3]))])
    cpp = dlomimic.core.BilateralCoupling(params)
    ref = NumpyCoupling(params)
    cpp.reset(start)
    ref.reset(start)
    rng = np.random.default_rng(4)
    for _ in range(500):
        fm = rng.normal(scale=[5, 5, 5, 0.5, 0.5, 0.5])
        fs = rng.normal(scale=[8, 8, 8, 0.8, 0.8, 0.8])
        got = cpp.step(fm, fs, 0.001)
        slave, master = ref.step(fm, fs, 0.001)
        np.testing.assert_allclose(got[:3], slave[:3], atol=1e-10)
        assert same_rotation(got[3:], slave[3:], 1e-10)
        np.testing.assert_allclose(cpp.master_pose[:3], master[:3], atol=1e-10)
        assert same_rotation(cpp.master_pose[3:], master[3:], 1e-10)


def test_wall_contact_is_felt_by_the_hand_and_the_slave_yields_f_over_ks():
    # Hand impedance k_h towards 4 cm inside a wall of stiffness k_w; ideal position-controlled slave.
    params = dlomimic.core.BilateralCouplingParams()
    c = dlomimic.core.BilateralCoupling(params)
    c.reset(np.array([0.5, 0.0, 0.8, 1, 0, 0, 0.0]))
    k_h, d_h, k_w, z_wall, z_target = 1200.0, 100.0, 5.0e4, 0.76, 0.72
    fs = np.zeros(6)
    for _ in range(6000):
        fm = np.zeros(6)
        fm[2] = k_h * (z_target - c.master_pose[2]) - d_h * c.master_twist[2]
        cmd = c.step(fm, fs, 0.001)
        fs = np.zeros(6)
        fs[2] = max(0.0, k_w * (z_wall - cmd[2]))
    f = fs[2]
    assert f > 10.0
    # Tolerance 0.1 % of the contact force at steady state.
    assert fm[2] == pytest.approx(-f, rel=1e-3)
    assert c.feedback[2] == pytest.approx(f, rel=1e-3)
    assert c.slave_offset[2] == pytest.approx(f / params.slave_stiffness, rel=1e-4)
    expected = (z_wall - z_target) / (1 / k_h + 1 / params.slave_stiffness + 1 / k_w)
    assert f == pytest.approx(expected, rel=1e-3)


def test_bad_input_is_rejected_with_named_errors():
    with pytest.raises(dlomimic.ParameterError, match="damping"):
        dlomimic.core.BilateralCouplingParams(damping=0.0)
    with pytest.raises(dlomimic.ParameterError, match="unknown field 'stiffness'"):
        dlomimic.core.BilateralCouplingParams(stiffness=1.0)
    c = dlomimic.core.BilateralCoupling()
    with pytest.raises(dlomimic.InvalidSample, match="f_slave"):
        c.step(np.zeros(6), np.array([0, 0, np.nan, 0, 0, 0]), 0.001)
    with pytest.raises(dlomimic.ParameterError, match=r"shape \(6,\)"):
        c.step(np.zeros(5), np.zeros(6), 0.001)


def test_session_free_space_slave_follows_the_hand_and_blocks_have_every_stream():
    simulator = sim.Simulator()
    session = sim.TeleopSession(simulator, block_capacity=500)
    start = np.asarray(session.pose("right"))
    target = start.copy()
    target[:3] += [0.05, -0.03, 0.04]
    session.move_to("right", target, 0.6)
    blocks = [session.run(500) for _ in range(3)]
    block = blocks[-1]
    assert set(block) >= {p for p, _ in dlomimic.recording.STREAMS}
    assert block["t"].shape == (500,) and block["right/pose"].shape == (500, 7)
    t = np.concatenate([b["t"] for b in blocks])
    np.testing.assert_allclose(np.diff(t), 0.001, atol=1e-9)
    # Free space: master, slave command and robot end at the intended pose.
    assert not session.moving("right")
    np.testing.assert_allclose(session.master_pose("right")[:3], target[:3], atol=2e-3)
    np.testing.assert_allclose(session.slave_command("right")[:3], session.master_pose("right")[:3], atol=1e-3)
    np.testing.assert_allclose(block["right/pose"][-1, :3], target[:3], atol=3e-3)
    # The left arm's hand held still.
    np.testing.assert_allclose(block["left/pose"][-1, :3], blocks[0]["left/pose"][0, :3], atol=2e-3)
    # The recorded streams are the robot's sensed state.
    np.testing.assert_allclose(block["right/pose"][-1], session.pose("right"), atol=1e-12)
    np.testing.assert_allclose(block["base_pose"][-1], simulator.base_pose(), atol=1e-12)


def test_teleop_window_headless_records_and_screenshots(tmp_path):
    import shutil
    import subprocess
    import sys

    import cv2

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run is not installed")
    png, h5 = tmp_path / "teleop.png", tmp_path / "teleop.h5"
    cmd = ["xvfb-run", "-a", sys.executable, "-m", "dlomimic.cli", "teleop", "--device", "keyboard",
           "--seconds", "3", "--screenshot", str(png), "--out", str(h5), "--width", "640",
           "--height", "480"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    image = cv2.imread(str(png))
    assert image is not None and image.shape[2] == 3
    assert image.std() > 10.0  # a rendered scene, not a blank frame
    demo = dlomimic.Demonstration.load(h5)
    assert demo.n_samples > 0
    np.testing.assert_allclose(np.diff(demo.t), 0.001, atol=1e-9)


def test_spacemouse_without_daemon_gives_a_clear_error():
    from dlomimic.simulation.teleop import SpaceMouseDevice

    try:
        device = SpaceMouseDevice()
    except dlomimic.Error as e:
        assert "spacemouse" in str(e) and "--device keyboard" in str(e)
    else:  # a real SpaceMouse is connected: it must poll
        u, _, _ = device.poll()
        assert u.shape == (6,)
        device.close()
