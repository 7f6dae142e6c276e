"""The teleoperation key map (dlomimic.simulation.teleop, `dlomimic teleop`) with a fake window: the twist
each key commands and its sign, Shift for 3x speed, G (gripper) and T (arm) on a press only; then
the window loop itself (`teleoperate`, the real simulator and coupling) driven by scripted keys:
the recorded hand moves the way the keys say, T switches the arm that moves, G closes and opens
the active gripper with the documented force; and the SpaceMouse's axes and buttons, through a
fake libspnav, mapped onto the same twist."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from dlomimic import so3
from dlomimic.simulation import teleop

LEFT_SHIFT, RIGHT_SHIFT = 340, 344  # GLFW key codes
PRESS, RELEASE, REPEAT = 1, 0, 2  # GLFW actions

#: The key map as the command's help documents it (dlomimic/simulation/teleop.py, `dlomimic teleop --help`):
#: key -> the twist component it drives, in units of the base speeds: [vx vy vz w_z w_tube].
DOCUMENTED = {"W": [1, 0, 0, 0, 0], "S": [-1, 0, 0, 0, 0], "A": [0, 1, 0, 0, 0], "D": [0, -1, 0, 0, 0],
              "R": [0, 0, 1, 0, 0], "F": [0, 0, -1, 0, 0], "Q": [0, 0, 0, 1, 0], "E": [0, 0, 0, -1, 0],
              "Z": [0, 0, 0, 0, 1], "X": [0, 0, 0, 0, -1]}


@dataclass
class Event:
    key: int
    action: int
    mods: int = 0


class FakeKeys:
    """The key state of a window: held keys and the queue of events since the last poll."""

    def __init__(self):
        self.held: set[int] = set()
        self.events: list[Event] = []

    def key_down(self, key: int) -> bool:
        return key in self.held

    def poll_keys(self) -> list[Event]:
        events, self.events = self.events, []
        return events


def twist(held=(), events=()):
    window = FakeKeys()
    window.held = {ord(k) if isinstance(k, str) else k for k in held}
    window.events = list(events)
    return teleop.KeyboardDevice(window).poll()


@pytest.mark.parametrize("key", sorted(DOCUMENTED))
def test_each_key_drives_its_documented_axis_with_its_sign(key):
    u, toggle, switch = twist([key])
    np.testing.assert_array_equal(u, DOCUMENTED[key] + [0])
    assert not toggle and not switch
    for shift in (LEFT_SHIFT, RIGHT_SHIFT):  # either Shift: three times the speed
        np.testing.assert_array_equal(twist([key, shift])[0], 3 * np.array(DOCUMENTED[key] + [0]))


def test_keys_add_up_and_opposite_keys_cancel():
    np.testing.assert_array_equal(twist("WARQZ")[0], [1, 1, 1, 1, 1, 0])
    np.testing.assert_array_equal(twist("SDFEX")[0], [-1, -1, -1, -1, -1, 0])
    np.testing.assert_array_equal(twist("WSADRFQEZX")[0], np.zeros(6))
    np.testing.assert_array_equal(twist(["W", "D", LEFT_SHIFT])[0], [3, -3, 0, 0, 0, 0])
    np.testing.assert_array_equal(twist([LEFT_SHIFT])[0], np.zeros(6))  # Shift alone moves nothing
    np.testing.assert_array_equal(twist(["G", "T", "Y"])[0], np.zeros(6))  # held G, T: no motion


def test_g_and_t_act_on_a_press_only():
    assert twist(events=[Event(ord("G"), PRESS)])[1:] == (True, False)
    assert twist(events=[Event(ord("T"), PRESS)])[1:] == (False, True)
    assert twist(events=[Event(ord("G"), PRESS), Event(ord("T"), PRESS)])[1:] == (True, True)
    for action in (RELEASE, REPEAT):  # letting go, or the key repeat of a held key: nothing
        assert twist(events=[Event(ord("G"), action), Event(ord("T"), action)])[1:] == (False, False)
    assert twist(events=[Event(ord("W"), PRESS)])[1:] == (False, False)
    u, toggle, _ = twist(held="W", events=[Event(ord("G"), PRESS)])  # a toggle while moving
    np.testing.assert_array_equal(u, [1, 0, 0, 0, 0, 0])
    assert toggle


# --- the window loop, scripted -----------------------------------------------------------------------

class ScriptedViewer(FakeKeys):
    """dlomimic.simulation.Viewer's interface for `teleoperate`, playing `script`: a list of phases
    (frames, held keys, keys pressed at the phase's first frame); closed after the last phase.
    Keeps every overlay text and the simulated time at the end of every frame."""

    script: list = []

    def __init__(self, simulator, width, height, title):
        super().__init__()
        self.simulator = simulator
        self.frames = [(held, pressed if i == 0 else "") for frames, held, pressed in self.script
                       for i in range(frames)]
        self.frame = 0
        self.paused = False
        self.overlays: list[str] = []
        self.times: list[float] = []
        self._load()
        ScriptedViewer.last = self

    def _load(self):
        if self.frame < len(self.frames):
            held, pressed = self.frames[self.frame]
            self.held = {ord(k) for k in held}
            self.events = [Event(ord(k), PRESS) for k in pressed]

    def is_open(self) -> bool:
        return self.frame < len(self.frames)

    def render(self) -> None:
        self.times.append(self.simulator.time)
        self.frame += 1
        self._load()

    def set_overlay(self, text: str) -> None:
        self.overlays.append(text)

    def clear_geoms(self) -> None:
        pass

    def add_arrow(self, *args) -> None:
        pass

    def close(self) -> None:
        pass


def test_the_window_loop_moves_the_active_hand_as_the_keys_say(tmp_path, monkeypatch):
    import dlomimic

    # Phases of frames: the right arm is active at the start (the loop's default).
    script = [(25, "", ""),        # 0: rest
              (40, "W", ""),       # 1: right hand forward (+x)
              (25, "", "T"),       # 2: T: the left arm is active now
              (40, "A", ""),       # 3: left hand left (+y)
              (40, "R", "G"),      # 4: G closes the left gripper, R lifts the left hand (+z)
              (40, "Q", "G")]      # 5: G opens it again, Q turns the left hand about the vertical (+yaw)
    monkeypatch.setattr(ScriptedViewer, "script", script)
    monkeypatch.setattr(dlomimic.simulation.simulator, "Viewer", ScriptedViewer)
    out = tmp_path / "teleop.h5"
    report = teleop.teleoperate(out=str(out), fps=60.0)
    viewer = ScriptedViewer.last
    starts = np.cumsum([0] + [frames for frames, *_ in script])
    assert viewer.frame == starts[-1]
    demo = dlomimic.Demonstration.load(out)
    assert report["samples"] == demo.n_samples and report["out"] == str(out)
    # The overlay names the active arm and the gripper state after each frame's keys.
    active = [text.splitlines()[1] for text in viewer.overlays]
    assert set(active[:starts[2]]) == {"active arm: right (T switches)"}
    assert set(active[starts[2]:]) == {"active arm: left (T switches)"}
    gripper = [text.splitlines()[2].split(" (G)")[0] for text in viewer.overlays]
    assert set(gripper[starts[4]:starts[5]]) == {"gripper: closed"}
    assert set(gripper[:starts[4]]) == set(gripper[starts[5]:]) == {"gripper: open"}

    # The first recorded sample of each phase: the one after the simulated time its previous frame ended at.
    phase = [0] + [int(np.searchsorted(demo.t, viewer.times[s - 1], side="right")) for s in starts[1:]]

    def moved(arm: str, k: int) -> np.ndarray:
        """Position change of `arm`'s hand over phase k."""
        pose = demo.arm(arm).pose
        return pose[min(phase[k + 1], len(pose)) - 1, :3] - pose[phase[k], :3]

    forward, left, up = moved("right", 1), moved("left", 3), moved("left", 4)
    assert forward[0] > 0.01 and abs(forward[0]) > 3 * np.abs(forward[1:]).max(), forward
    assert left[1] > 0.01 and abs(left[1]) > 3 * np.abs(left[[0, 2]]).max(), left
    assert up[2] > 0.01 and abs(up[2]) > 3 * np.abs(up[:2]).max(), up
    # Only the active arm moves: the left rests while the right goes forward, and the other way.
    assert np.abs(moved("left", 1)).max() < 0.003 and np.abs(moved("right", 3)).max() < 0.003
    # Q: a positive turn about the base's vertical axis.
    pose = demo.arm("left").pose
    turn = so3.log(so3.multiply(pose[-1, 3:], so3.conjugate(pose[phase[5], 3:])))
    assert turn[2] > 0.05 and abs(turn[2]) > 3 * np.abs(turn[:2]).max(), turn
    # G: the left gripper command goes to the documented 100 N and back to 0; the right's stays open.
    command = demo.arm("left").gripper_command
    assert np.all(command[:phase[4]] == 0.0) and np.all(command[phase[4]:phase[5]] == teleop.GRASP_FORCE)
    assert np.all(command[phase[5]:] == 0.0) and np.all(demo.arm("right").gripper_command == 0.0)


# --- the SpaceMouse (libspnav) ------------------------------------------------------------------------

class FakeSpnav:
    """libspnav's poll call: fills the event the device passes by reference, one queued event per call."""

    def __init__(self, events):
        self.events = list(events)

    def spnav_poll_event(self, reference) -> int:
        if not self.events:
            return 0
        kind, values = self.events.pop(0)
        event = reference._obj  # ctypes.byref(...) keeps the object it points to
        event.type = kind
        target = event.motion if kind == 1 else event.button
        for name, value in values.items():
            setattr(target, name, value)
        return 1


def spacemouse(events):
    device = teleop.SpaceMouseDevice.__new__(teleop.SpaceMouseDevice)  # no daemon: the poll alone
    device.lib, device.u = FakeSpnav(events), np.zeros(6)
    return device


def motion(**axes):
    return 1, {name: axes.get(name, 0) for name in ("x", "y", "z", "rx", "ry", "rz")}


@pytest.mark.parametrize("axes, expected", [
    # libspnav: x right, y up, z towards the user; the hand: +x away from the user, +y left, +z up.
    ({"z": -175}, [0.5, 0, 0, 0, 0]),   # cap pushed away: forward, as W
    ({"x": 175}, [0, -0.5, 0, 0, 0]),   # to the right: -y, as D
    ({"y": 175}, [0, 0, 0.5, 0, 0]),    # pulled up: +z, as R
    ({"ry": 175}, [0, 0, 0, 0.5, 0]),   # turned about the vertical: yaw, as Q
    ({"rz": -175}, [0, 0, 0, 0, 0.5]),  # rolled about the axis pointing away: about the tube, as Z
    ({"z": -700, "x": -1000}, [1, 1, 0, 0, 0]),  # beyond full deflection (350): clipped to the base speed
])
def test_the_spacemouse_axes_drive_the_same_twist_as_the_keys(axes, expected):
    u, toggle, switch = spacemouse([motion(**axes)]).poll()
    np.testing.assert_allclose(u, expected + [0], atol=1e-15)
    assert not toggle and not switch


def test_the_spacemouse_buttons_and_a_held_deflection():
    device = spacemouse([motion(z=-350), (2, {"press": 1, "bnum": 0}), (2, {"press": 0, "bnum": 0})])
    u, toggle, switch = device.poll()
    np.testing.assert_array_equal(u, [1, 0, 0, 0, 0, 0])
    assert (toggle, switch) == (True, False)  # button 0: the gripper; its release: nothing more
    device.lib.events = [(2, {"press": 1, "bnum": 1})]
    u, toggle, switch = device.poll()
    np.testing.assert_array_equal(u, [1, 0, 0, 0, 0, 0])  # no new motion event: the cap is still deflected
    assert (toggle, switch) == (False, True)  # button 1: the arm
