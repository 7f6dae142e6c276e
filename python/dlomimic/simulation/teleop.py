"""A person teleoperates the simulated robot from a window and records a
demonstration.

The person moves the intended pose of the ACTIVE arm's hand in Cartesian space (robot base frame)
with the keyboard or a 3Dconnexion SpaceMouse (libspnav + spacenavd); the same bilateral coupling
and 1 kHz loop as the virtual operator (`dlomimic.simulation.TeleopSession`) carry it to the robot. The
window (`dlomimic.simulation.Viewer`, GLFW) shows the scene, a red arrow per arm with the measured force
(visual force feedback, 1 cm per N) and an overlay with the state; every simulated sample goes to
an HDF5 demonstration file (`DemonstrationWriter`).

Key map (keyboard device; hold Shift for 3x speed):
    W / S      hand forward / back (+x / -x, away from / towards the robot)   [0.08 m/s]
    A / D      hand left / right (+y / -y)
    R / F      hand up / down (+z / -z)
    Q / E      rotate about the vertical axis (yaw + / -)                      [0.5 rad/s]
    Z / X      rotate about the gripper's x axis (along the held tube)
    G          close / open the active gripper (100 N)
    T          switch the active arm (left / right)
  window (built in): left drag rotate, right drag move, scroll zoom, Tab camera, Space pause,
    C contacts, H help, Esc quit.
SpaceMouse: translation and rotation of the cap move the hand (same axes), button 0 toggles the
gripper, button 1 switches the arm.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import json
import time
from typing import Optional

import numpy as np

from .. import so3

KEY_MAP = __doc__[__doc__.index("Key map"):]

LINEAR_SPEED = 0.08  #: hand speed per held key [m/s]
ANGULAR_SPEED = 0.5  #: hand rotation speed per held key [rad/s]
GRASP_FORCE = 100.0  #: gripper closing force [N]
ARROW_SCALE = 0.01  #: force arrow length per newton [m/N]
MAX_LAG_S = 0.1  #: simulated time per frame at most [s]
GLFW_KEY_LEFT_SHIFT, GLFW_KEY_RIGHT_SHIFT = 340, 344

# key -> (index into the 6-vector [vx vy vz wz w_tube -], sign)
_MOTION_KEYS = {"W": (0, 1), "S": (0, -1), "A": (1, 1), "D": (1, -1), "R": (2, 1), "F": (2, -1),
                "Q": (3, 1), "E": (3, -1), "Z": (4, 1), "X": (4, -1)}


class KeyboardDevice:
    """Velocities from the held keys of the window."""

    def __init__(self, viewer):
        self.viewer = viewer

    def poll(self):
        """Returns (twist command (6,) in units of the base speeds, toggled gripper, switched arm)."""
        toggle = switch = False
        for event in self.viewer.poll_keys():
            if event.action == 1 and event.key == ord("G"):
                toggle = True
            if event.action == 1 and event.key == ord("T"):
                switch = True
        u = np.zeros(6)
        for key, (i, sign) in _MOTION_KEYS.items():
            if self.viewer.key_down(ord(key)):
                u[i] += sign
        if self.viewer.key_down(GLFW_KEY_LEFT_SHIFT) or self.viewer.key_down(GLFW_KEY_RIGHT_SHIFT):
            u *= 3.0
        return u, toggle, switch

    def close(self):
        pass


class _SpnavMotion(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("x", ctypes.c_int), ("y", ctypes.c_int), ("z", ctypes.c_int),
                ("rx", ctypes.c_int), ("ry", ctypes.c_int), ("rz", ctypes.c_int),
                ("period", ctypes.c_uint), ("data", ctypes.POINTER(ctypes.c_int))]


class _SpnavButton(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("press", ctypes.c_int), ("bnum", ctypes.c_int)]


class _SpnavEvent(ctypes.Union):
    _fields_ = [("type", ctypes.c_int), ("motion", _SpnavMotion), ("button", _SpnavButton)]


class SpaceMouseDevice:
    """A 3Dconnexion SpaceMouse through libspnav (needs the spacenavd daemon)."""

    FULL_SCALE = 350.0  #: libspnav's typical full deflection [-]

    def __init__(self):
        from .. import Error

        name = ctypes.util.find_library("spnav")
        if name is None:
            raise Error("teleop --device spacemouse: libspnav is not installed (Debian package "
                        "libspnav0); use --device keyboard")
        self.lib = ctypes.CDLL(name)
        if self.lib.spnav_open() == -1:
            raise Error("teleop --device spacemouse: cannot connect to the spacenavd daemon "
                        "(spnav_open failed: is spacenavd running and a SpaceMouse plugged in?); "
                        "use --device keyboard")
        self.u = np.zeros(6)

    def poll(self):
        toggle = switch = False
        event = _SpnavEvent()
        while self.lib.spnav_poll_event(ctypes.byref(event)):
            if event.type == 1:  # SPNAV_EVENT_MOTION: x right, y up, z towards the user
                m = event.motion
                s = 1.0 / self.FULL_SCALE
                self.u = np.clip(np.array([-m.z * s, -m.x * s, m.y * s, m.ry * s, -m.rz * s, 0.0]), -1, 1)
            elif event.type == 2 and event.button.press:  # SPNAV_EVENT_BUTTON
                toggle |= event.button.bnum == 0
                switch |= event.button.bnum == 1
        return self.u.copy(), toggle, switch

    def close(self):
        self.lib.spnav_close()


def teleoperate(device: str = "keyboard", out: Optional[str] = None, seconds: Optional[float] = None,
                screenshot: Optional[str] = None, width: int = 1200, height: int = 800,
                fps: float = 60.0, overwrite: bool = False, layout: str = "offset") -> dict:
    """Runs the window loop on the testbed layout `layout` ("offset" or "inline", docs/simulation.md);
    returns {'sim_time_s', 'wall_time_s', 'samples', 'out'}. An existing `out` is refused unless
    `overwrite`."""
    from .. import ParameterError
    from . import simulator as _sim
    from ..recording.state import drain_state_log, start_state_log
    from ..recording.writer import DemonstrationWriter
    from .view import save_screenshot, sleep_rest_of_frame

    if device not in ("keyboard", "spacemouse"):
        raise ParameterError(f"teleop: device must be 'keyboard' or 'spacemouse', got {device!r}")
    if seconds is not None and not seconds > 0:
        raise ParameterError(f"teleop: seconds must be > 0, got {seconds}")
    scene = _sim.SceneParams(constraints=_sim.constraint_layout(layout))
    simulator = _sim.Simulator(scene)
    session = _sim.TeleopSession(simulator, block_capacity=1000)
    input_device = SpaceMouseDevice() if device == "spacemouse" else None
    viewer = _sim.Viewer(simulator, width, height, "dlomimic teleop")
    if input_device is None:
        input_device = KeyboardDevice(viewer)
    # The simulator state for dlomimic.simulation.render (sim_state/), drained with every frame's block.
    writer = (DemonstrationWriter(out, json.dumps(scene.to_dict(), sort_keys=True), overwrite=overwrite,
                                  **start_state_log(simulator, drain_interval=MAX_LAG_S))
              if out else None)
    base = np.asarray(simulator.base_pose())
    active = "right"
    intent = {arm: np.asarray(session.pose(arm), dtype=float) for arm in ("left", "right")}
    gripper = {"left": 0.0, "right": 0.0}
    start = last = time.perf_counter()
    frame_period = 1.0 / fps
    samples, pixels = 0, None
    try:
        while viewer.is_open():
            now = time.perf_counter()
            if seconds is not None and now - start >= seconds:
                break
            u, toggle, switch = input_device.poll()
            if switch:
                active = "left" if active == "right" else "right"
            if toggle:
                gripper[active] = 0.0 if gripper[active] > 0 else GRASP_FORCE
                session.set_gripper(active, gripper[active])
            frame_dt = min(now - last, MAX_LAG_S)
            last = now
            if not viewer.paused and frame_dt > 0:
                pose = intent[active]
                pose[:3] += LINEAR_SPEED * frame_dt * u[:3]
                q = pose[3:]
                tube_axis = so3.rotate(q, np.array([1.0, 0.0, 0.0]))
                rotvec = ANGULAR_SPEED * frame_dt * (u[3] * np.array([0.0, 0.0, 1.0]) + u[4] * tube_axis)
                pose[3:] = so3.multiply(so3.exp(rotvec), q)
                pose[3:] /= np.linalg.norm(pose[3:])
                session.move_to(active, pose, frame_dt)
                block = session.run(max(1, int(round(frame_dt / simulator.timestep))))
                samples += len(block["t"])
                if writer is not None:
                    writer.append_block(block)
                    drain_state_log(simulator, writer)
            viewer.clear_geoms()
            for arm in ("left", "right"):
                p = np.asarray(session.pose(arm))
                f = np.asarray(session.wrench(arm))[:3]
                tip = base[:3] + so3.rotate(base[3:], p[:3])
                if np.linalg.norm(f) > 0.5:
                    viewer.add_arrow(tip, tip + ARROW_SCALE * so3.rotate(base[3:], f), 0.006,
                                     [1.0, 0.15, 0.1, 1.0] if arm == active else [1.0, 0.6, 0.5, 0.7])
            f = np.asarray(session.wrench(active))[:3]
            viewer.set_overlay(
                f"teleop ({device})  t = {simulator.time:.1f} s\n"
                f"active arm: {active} (T switches)\n"
                f"gripper: {'closed' if gripper[active] > 0 else 'open'} (G)  "
                f"grasp point: {session.grasp_point(active):.3f} m\n"
                f"force: {np.linalg.norm(f):.1f} N\n"
                + (f"recording: {out} ({samples / 1000.0:.1f} s)" if out else "not recording")
                + "\nWASD/RF move, QE/ZX rotate, Shift fast, H help")
            viewer.render()
            sleep_rest_of_frame(now, frame_period)
        if screenshot and viewer.is_open():
            pixels = viewer.read_pixels()
    finally:
        wall = time.perf_counter() - start
        viewer.close()
        input_device.close()
        if writer is not None:
            writer.set_sim_attrs(**{f"constraint_{i + 1}": bool(v)
                                    for i, v in enumerate(simulator.constraint_status())})
            writer.close()
    if screenshot:
        save_screenshot(pixels, screenshot, "teleop")
    return {"sim_time_s": simulator.time, "wall_time_s": wall, "samples": samples, "out": out}
