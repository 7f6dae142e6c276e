"""The robot wire protocol (docs/robots.md) as Python `struct` layouts: the server's side of every
message but the STEP's state (packed in C++, `dlomimic._core.remote.serve_step`), and what a test
double or a vendor's Python server needs to speak it. The layouts are the C++ ones
(cpp/include/dlomimic/remote/protocol.hpp); `tests/python/test_remote.py` checks that both agree.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

MAGIC = b"DLRB"
VERSION = 1

HELLO, STEP, CAPTURE, STATUS, HOLD, CAMERA, ERROR = 1, 2, 3, 4, 5, 6, 255
TYPE_NAMES = {HELLO: "HELLO", STEP: "STEP", CAPTURE: "CAPTURE", STATUS: "STATUS", HOLD: "HOLD", CAMERA: "CAMERA",
              ERROR: "ERROR"}
#: ErrorBlock codes.
BAD_VERSION, BAD_SESSION, BAD_MESSAGE, UNAVAILABLE = 1, 2, 3, 4

#: magic, version, type, session id, cycle counter.
HEADER = struct.Struct("<4sHHQQ")
#: per arm (left, right): pose (7) and gripper force (1).
COMMANDS = struct.Struct("<16d")
#: status, fault text length, robot time, the server's step time, 2 x ArmState (30 each), testbed estimate (7).
STATE = struct.Struct("<iIdd67d")
#: period, the server's hold timeout, lockstep.
HELLO_INFO = struct.Struct("<ddB7x")
#: constraint_1, constraint_2, session active, held, the commanded pose of each arm (2 x 7).
STATUS_BLOCK = struct.Struct("<BBBB4x14d")
#: width, height, fx, fy, cx, cy, camera pose (7), optical frame (0 opencv, 1 opengl).
CAPTURE_INFO = struct.Struct("<IIdddd7dB7x")
#: code, text length (the UTF-8 text follows).
ERROR_BLOCK = struct.Struct("<II")
MAX_FAULT_TEXT = 256
OPTICAL_FRAMES = ("opencv", "opengl")

ARM_FIELDS = (("pose", 7), ("wrench", 6), ("q", 7), ("qd", 7), ("gripper_opening", 1),
              ("gripper_command", 1), ("grasp_point", 1))


@dataclass(frozen=True)
class Header:
    version: int
    type: int
    session: int
    cycle: int


def header(kind: int, session: int = 0, cycle: int = 0) -> bytes:
    return HEADER.pack(MAGIC, VERSION, kind, session, cycle)


def parse_header(message: bytes) -> Header | None:
    """The header of `message`, or None if it is shorter than a header or not this protocol."""
    if len(message) < HEADER.size:
        return None
    magic, version, kind, session, cycle = HEADER.unpack_from(message)
    return Header(version, kind, session, cycle) if magic == MAGIC else None


def error(code: int, text: str, session: int = 0, cycle: int = 0) -> bytes:
    data = text.encode()
    return header(ERROR, session, cycle) + ERROR_BLOCK.pack(code, len(data)) + data


def state_block(time: float, arms, testbed, *, status: int = 0, fault: str = "", server_step_s: float = 0.0) -> bytes:
    """A StateBlock from numbers: arms is (left, right), each a mapping of ARM_FIELDS."""
    values = []
    for arm in arms:
        for name, size in ARM_FIELDS:
            values.extend(np.broadcast_to(np.asarray(arm[name], float), (size,)).tolist())
    text = fault.encode()[:MAX_FAULT_TEXT]
    return STATE.pack(status, len(text), time, server_step_s, *values, *np.asarray(testbed, float).tolist()) + text


def parse_state(block: bytes) -> dict:
    """A StateBlock as a dict: status, time, server_step_s, left/right (dicts of ARM_FIELDS), testbed, fault."""
    status, n, time, step, *values = STATE.unpack_from(block)
    out = {"status": status, "time": time, "server_step_s": step, "fault": block[STATE.size:STATE.size + n].decode()}
    i = 0
    for arm in ("left", "right"):
        fields = {}
        for name, size in ARM_FIELDS:
            fields[name] = np.array(values[i:i + size]) if size > 1 else values[i]
            i += size
        out[arm] = fields
    out["testbed"] = np.array(values[i:i + 7])
    return out
