"""A robot in another process, over the robot wire protocol (docs/robots.md) on ZeroMQ.

- `RemoteRobot(address, *, timeout_s=0.1, connect_timeout_s=10.0, trace_cycles=0)`: the client, a
  `dlomimic.RobotInterface` written in C++ (cppzmq): run_plan's 1 kHz loop on it never takes the
  GIL. `constraint_status()` is the judge; `hold()` (or leaving a `with` block) ends the session
  with both arms held. A late, foreign or malformed reply ends the session (`robot_fault`).
- `RemoteCamera(address, *, timeout_s=10.0)`: the server's camera as a
  `dlomimic.perception.Camera`.
- `RobotServer(robot, address, ...)`: the server side around any RobotInterface;
  `dlomimic.remote.simulation.simulated_server(...)` builds the simulated robot of a
  demonstration's scene for it (`dlomimic robot serve`).
"""
from __future__ import annotations

import math

import numpy as np

from .._core import ParameterError, RobotError
from .._core import remote as _remote
from . import protocol as _p

RemoteRobot = _remote.RemoteRobot
PROTOCOL_VERSION = _remote.PROTOCOL_VERSION

__all__ = ["RemoteRobot", "RemoteCamera", "RobotServer", "PROTOCOL_VERSION"]


def __getattr__(name):
    if name == "RobotServer":  # pyzmq and the server only when asked for
        from .server import RobotServer

        return RobotServer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class RemoteCamera:
    """The camera of a robot server as a `dlomimic.perception.Camera`: ``capture() -> (rgb, depth)``
    (one CAPTURE request), ``pose()`` (the camera pose in the robot base frame at the last capture),
    ``intrinsics`` and ``optical_frame`` (asked at construction, CAMERA). A reply later than
    timeout_s raises RobotError (run_plan: robot_fault)."""

    def __init__(self, address: str, *, timeout_s: float = 10.0):
        import zmq

        if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
            raise ParameterError(f"RemoteCamera: timeout_s must be finite and > 0 s, got {timeout_s!r}")
        self.address, self.timeout_s = address, float(timeout_s)
        self._context = zmq.Context()
        self._socket = self._context.socket(zmq.DEALER)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.connect(address)
        self.captures = 0  #: frames captured so far
        info = self._request(_p.CAMERA)
        self.width, self.height, self.intrinsics, pose, frame = self._parse_info(info, _p.HEADER.size)
        self.optical_frame = _p.OPTICAL_FRAMES[frame]
        self._pose = None if np.isnan(pose).any() else pose

    def _request(self, kind: int) -> bytes:
        import zmq

        self._socket.send(_p.header(kind), zmq.DONTWAIT)
        poller = zmq.Poller()
        poller.register(self._socket, zmq.POLLIN)
        while True:
            if not poller.poll(math.ceil(self.timeout_s * 1000)):
                raise RobotError(f"RemoteCamera ({self.address}): no reply to {_p.TYPE_NAMES[kind]} within "
                                 f"{self.timeout_s:g} s")
            reply = self._socket.recv()
            h = _p.parse_header(reply)
            if h is not None and h.type == _p.ERROR:
                code, n = _p.ERROR_BLOCK.unpack_from(reply, _p.HEADER.size)
                text = reply[_p.HEADER.size + _p.ERROR_BLOCK.size:][:n].decode()
                raise RobotError(f"RemoteCamera ({self.address}): the server refused {_p.TYPE_NAMES[kind]}: {text}")
            if h is not None and h.type == kind:
                return reply
            # a reply to an earlier, timed-out request: not this one

    @staticmethod
    def _parse_info(reply: bytes, offset: int):
        width, height, fx, fy, cx, cy, *rest = _p.CAPTURE_INFO.unpack_from(reply, offset)
        return width, height, (fx, fy, cx, cy), np.array(rest[:7]), rest[7]

    def capture(self) -> tuple[np.ndarray, np.ndarray]:
        reply = self._request(_p.CAPTURE)
        offset = _p.HEADER.size
        width, height, self.intrinsics, pose, _ = self._parse_info(reply, offset)
        offset += _p.CAPTURE_INFO.size
        n = width * height
        if len(reply) != offset + 7 * n:
            raise RobotError(f"RemoteCamera ({self.address}): a CAPTURE reply of {len(reply)} bytes for "
                             f"{width} x {height} px")
        rgb = np.frombuffer(reply, np.uint8, 3 * n, offset).reshape(height, width, 3)
        depth = np.frombuffer(reply, np.float32, n, offset + 3 * n).reshape(height, width)
        self.width, self.height, self._pose = width, height, pose
        self.captures += 1
        return rgb, depth

    def pose(self) -> np.ndarray:
        if self._pose is None:
            raise ParameterError("RemoteCamera.pose(): no frame captured yet (call capture() first)")
        return self._pose

    def close(self) -> None:
        self._socket.close()
        self._context.term()
