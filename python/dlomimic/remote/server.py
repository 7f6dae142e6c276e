"""A robot server: any `dlomimic.RobotInterface` (the simulated robot, or a vendor's driver) behind
the robot wire protocol (docs/robots.md) on a ZeroMQ ROUTER socket (pyzmq). One client session at
a time; the per-cycle STEP is applied and packed in C++ (`_core.remote.serve_step`, GIL released
while the robot steps).

The watchdog: after a STEP the server expects the next STEP within `hold_timeout_s`. If none comes,
it commands both arms to hold their measured poses and ends the session; every later request of
that session is refused (BAD_SESSION), as a robot controller that stopped on a lost connection
needs a new session. Any other request of the client (STATUS, CAPTURE) disarms the watchdog until
the next STEP: the client has left its control loop on purpose (the look of a grasp), and the arms
hold their last command meanwhile.
"""
from __future__ import annotations

import logging
import math
import secrets
import time
from typing import Callable, Sequence

import numpy as np

from .._core import ParameterError
from .._core import remote as _remote
from . import protocol as p

__all__ = ["RobotServer", "DEFAULT_HOLD_TIMEOUT"]

log = logging.getLogger(__name__)

#: The server's watchdog [s]: longer than the client's default timeout (RemoteRobot, 0.1 s), so a
#: client that is alive notices a problem first and ends the session itself; the watchdog is the
#: backstop for a client that vanished.
DEFAULT_HOLD_TIMEOUT = 0.5
ARMS = ("left", "right")


class RobotServer:
    """Serves `robot` at `address` ("tcp://127.0.0.1:5555").

    camera: optional `dlomimic.perception.Camera` (CAPTURE); judge: optional ``judge() -> (bool,
    bool)`` (STATUS; the simulator's constraint_status); lockstep: the robot waits for every STEP
    (a simulator); hold_timeout_s: the watchdog (see the module).
    """

    def __init__(self, robot, address: str, *, camera=None, judge: Callable[[], Sequence[bool]] | None = None,
                 lockstep: bool = True, hold_timeout_s: float = DEFAULT_HOLD_TIMEOUT):
        import zmq

        if not (isinstance(hold_timeout_s, (int, float)) and math.isfinite(hold_timeout_s) and hold_timeout_s > 0):
            raise ParameterError(f"RobotServer: hold_timeout_s must be finite and > 0 s, got {hold_timeout_s!r}")
        self.robot, self.camera, self.judge = robot, camera, judge
        self.lockstep = bool(lockstep)
        self.hold_timeout_s = float(hold_timeout_s)
        self.period = float(robot.period())
        self._context = zmq.Context()
        self.socket = self._context.socket(zmq.ROUTER)
        self.socket.setsockopt(zmq.LINGER, 0)
        try:
            self.socket.bind(address)
        except zmq.ZMQError as error:
            self.socket.close()
            raise ParameterError(f"RobotServer: cannot bind '{address}': {error}") from None
        self.address = self.socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self.session = 0  #: the current session id (0: none yet)
        self.active = False  #: a session is running
        self.held: str | None = None  #: why the last session ended (the arms were held), None while it runs
        self.cycle = 0  #: STEPs served in the session
        self.sessions = 0  #: sessions opened
        self._armed_at: float | None = None  # monotonic time of the last STEP reply while cycling
        self._frame_shape: tuple[int, int] | None = None  # (height, width) of the last capture

    # ---- the loop ------------------------------------------------------------------------------
    def serve(self, should_stop: Callable[[], bool] = lambda: False) -> None:
        """Answers requests until `should_stop()` is true (checked at least every 0.1 s)."""
        import zmq

        poller = zmq.Poller()
        poller.register(self.socket, zmq.POLLIN)
        while not should_stop():
            wait = 0.1
            if self._armed_at is not None:
                wait = min(wait, max(0.0, self._armed_at + self.hold_timeout_s - time.monotonic()))
            ready = poller.poll(math.ceil(wait * 1000))
            self._watchdog()
            if not ready:
                continue
            frames = self.socket.recv_multipart(copy=True)
            if len(frames) < 2:
                continue
            self._watchdog()  # a request that waited longer than the watchdog (the server was stopped)
            self.socket.send_multipart([frames[0], self.handle(frames[-1])], copy=False)

    def close(self) -> None:
        if self.active:
            self._hold("the server is shutting down")
        self.socket.close()
        self._context.term()

    # ---- one request -----------------------------------------------------------------------------
    def handle(self, message: bytes) -> bytes:
        """The reply to one request."""
        h = p.parse_header(message)
        if h is None:
            return p.error(p.BAD_MESSAGE, "not a dlomimic robot protocol message", self.session)
        if h.version != p.VERSION:
            return p.error(p.BAD_VERSION, f"protocol version {h.version}, this server speaks {p.VERSION}", self.session)
        try:
            if h.type == p.STEP:
                return self._step(h, message)
            self._armed_at = None  # the client left its control loop on purpose
            if h.type == p.HELLO:
                return self._hello()
            if h.type == p.STATUS:
                return self._status()
            if h.type == p.CAPTURE:
                return self._capture()
            if h.type == p.CAMERA:
                return self._camera_info()
            if h.type == p.HOLD:
                if self.active and h.session == self.session:
                    self._hold("the client asked for it")
                    return p.header(p.HOLD, self.session, h.cycle)
                return p.error(p.BAD_SESSION, self._session_text(h.session), self.session, h.cycle)
            return p.error(p.BAD_MESSAGE, f"unknown message type {h.type}", self.session, h.cycle)
        except Exception as error:  # the robot or the camera failed: hold, tell the client
            log.exception("robot server: %s request failed", p.TYPE_NAMES.get(h.type, h.type))
            if self.active:
                self._hold(f"the robot raised {type(error).__name__}: {error}")
            return p.error(p.BAD_SESSION, f"the server's robot failed: {type(error).__name__}: {error}",
                           self.session, h.cycle)

    def _hello(self) -> bytes:
        if self.active:
            self._hold("a new session took over")
        self.session = secrets.randbits(63) | 1  # never 0
        self.active, self.held, self.cycle = True, None, 0
        self.sessions += 1
        log.info("robot server: session %d opened", self.session)
        return (p.header(p.HELLO, self.session) + p.HELLO_INFO.pack(self.period, self.hold_timeout_s, self.lockstep)
                + _remote.state_block(self.robot))

    def _step(self, h: p.Header, message: bytes) -> bytes:
        if not self.active or h.session != self.session:
            return p.error(p.BAD_SESSION, self._session_text(h.session), self.session, h.cycle)
        if h.cycle != self.cycle + 1:
            self._hold(f"a STEP for cycle {h.cycle} after cycle {self.cycle}")
            return p.error(p.BAD_MESSAGE, f"STEP for cycle {h.cycle}, expected {self.cycle + 1}; the arms are held",
                           self.session, h.cycle)
        if len(message) != p.HEADER.size + p.COMMANDS.size:
            return p.error(p.BAD_MESSAGE, f"a STEP has {p.HEADER.size + p.COMMANDS.size} bytes, got {len(message)}",
                           self.session, h.cycle)
        block = _remote.serve_step(self.robot, message[p.HEADER.size:])
        self.cycle = h.cycle
        self._armed_at = time.monotonic()
        return p.header(p.STEP, self.session, h.cycle) + block

    def _status(self) -> bytes:
        c1, c2 = (False, False) if self.judge is None else (bool(c) for c in self.judge())
        commanded = []
        for arm in ARMS:
            pose = getattr(self.robot, "commanded_pose", None)
            commanded.extend(np.asarray(pose(arm), float).tolist() if pose is not None else [math.nan] * 7)
        return p.header(p.STATUS, self.session) + p.STATUS_BLOCK.pack(c1, c2, self.active, self.held is not None,
                                                                      *commanded)

    def _capture(self) -> bytes:
        if self.camera is None:
            return p.error(p.UNAVAILABLE, "this robot server has no camera", self.session)
        rgb, depth = self.camera.capture()
        rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
        depth = np.ascontiguousarray(depth, dtype=np.float32)
        if rgb.shape != depth.shape + (3,):
            raise ParameterError(f"the camera's rgb has shape {rgb.shape}, its depth {depth.shape}")
        self._frame_shape = depth.shape
        return (p.header(p.CAPTURE, self.session) + self._camera_block(np.asarray(self.camera.pose(), float))
                + rgb.tobytes() + depth.tobytes())

    def _camera_info(self) -> bytes:
        if self.camera is None:
            return p.error(p.UNAVAILABLE, "this robot server has no camera", self.session)
        try:
            pose = np.asarray(self.camera.pose(), float)
        except ParameterError:  # no capture yet
            pose = np.full(7, math.nan)
        return p.header(p.CAMERA, self.session) + self._camera_block(pose)

    def _camera_block(self, pose: np.ndarray) -> bytes:
        height, width = self._frame_shape or (getattr(self.camera, "height", 0), getattr(self.camera, "width", 0))
        frame = p.OPTICAL_FRAMES.index(getattr(self.camera, "optical_frame", "opencv"))
        return p.CAPTURE_INFO.pack(width, height, *(float(v) for v in self.camera.intrinsics), *pose.tolist(), frame)

    # ---- the hold ------------------------------------------------------------------------------
    def _watchdog(self) -> None:
        if self._armed_at is not None and time.monotonic() - self._armed_at > self.hold_timeout_s:
            self._hold(f"no STEP within the server's hold timeout of {1e3 * self.hold_timeout_s:.0f} ms")

    def _hold(self, reason: str) -> None:
        """Both arms commanded to hold their measured poses; the session ends."""
        for arm in ARMS:
            try:
                self.robot.command_pose(arm, np.asarray(self.robot.state(arm).pose, float))
            except Exception as error:  # a safety-stopped arm holds already
                log.warning("robot server: the hold of the %s arm: %s: %s", arm, type(error).__name__, error)
        self.active, self.held, self._armed_at = False, reason, None
        log.warning("robot server: session %d ended after %d cycles, both arms held: %s", self.session, self.cycle,
                    reason)

    def _session_text(self, session: int) -> str:
        if self.session == 0:
            return f"unknown session {session}: this server has opened no session (was it restarted?)"
        if session != self.session:
            return f"unknown session {session}: this server's session is {self.session} (was it restarted?)"
        return f"session {session} has ended: {self.held}"
