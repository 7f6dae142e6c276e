"""Helpers of the remote-robot tests: a demonstration file of the default scene (no physics), a
`dlomimic robot serve` process, a raw protocol client, a test-double server and a locator that
grasps at the plan's demonstrated pose."""
from __future__ import annotations

import re
import subprocess
import sys
import threading

import numpy as np

import dlomimic
from dlomimic.remote import protocol as p

IDENTITY = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def scene_demonstration(path, scene=None):
    """A two-sample Demonstration file whose only use is its scene (default SceneParams)."""
    from dlomimic.remote.simulation import scene_demonstration as write

    write(path, scene)
    return path


class Server:
    """`dlomimic robot serve` in its own process; `address` once it is ready."""

    def __init__(self, demo, *args, address="tcp://127.0.0.1:*", cpu=None):
        command = [sys.executable, "-m", "dlomimic", "robot", "serve", "--demo", str(demo), "--address", address,
                   *args]
        if cpu is not None:
            command = ["taskset", "-c", str(cpu), *command]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.process.stdout.readline()
        match = re.search(r" at (tcp://\S+) ", line)
        if match is None:
            self.process.kill()
            raise RuntimeError(f"robot serve did not start: {line!r} {self.process.stderr.read()}")
        self.address = match.group(1)
        self.pid = self.process.pid

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process.stdout.close()
        self.process.stderr.close()


class RawClient:
    """The protocol by hand (pyzmq DEALER), for what RemoteRobot would not send."""

    def __init__(self, address):
        import zmq

        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.DEALER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.RCVTIMEO, 10000)
        self.socket.connect(address)

    def request(self, message: bytes) -> tuple[p.Header, bytes]:
        self.socket.send(message)
        reply = self.socket.recv()
        return p.parse_header(reply), reply[p.HEADER.size:]

    def hello(self):
        h, body = self.request(p.header(p.HELLO))
        return h, p.parse_state(body[p.HELLO_INFO.size:])

    def status(self) -> dict:
        h, body = self.request(p.header(p.STATUS))
        c1, c2, active, held, *commanded = p.STATUS_BLOCK.unpack(body)
        return {"active": bool(active), "held": bool(held), "left": np.array(commanded[:7]),
                "right": np.array(commanded[7:])}

    def close(self):
        self.socket.close()
        self.context.term()


def error_text(body: bytes) -> str:
    code, n = p.ERROR_BLOCK.unpack_from(body)
    return body[p.ERROR_BLOCK.size:p.ERROR_BLOCK.size + n].decode()


class DoubleServer(threading.Thread):
    """A test double of a robot server (pyzmq ROUTER in a thread): a kinematic robot whose pose is
    its last command, period 1 ms. `misbehave(cycle, reply) -> reply | None` may rewrite the STEP
    reply of a cycle (None: send nothing). Records every request type it got."""

    def __init__(self, misbehave=lambda cycle, reply: reply, session=1234, lockstep=True):
        import zmq

        super().__init__(daemon=True)
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.ROUTER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.bind("tcp://127.0.0.1:*")
        self.address = self.socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self.misbehave, self.session, self.lockstep = misbehave, session, lockstep
        self.pose = {"left": np.r_[0.4, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0], "right": np.r_[0.4, -0.2, 0.3, 1.0, 0.0, 0.0, 0.0]}
        self.gripper = {"left": 0.0, "right": 0.0}
        self.cycle = 0
        self.received: list[int] = []
        self.stopping = False

    def arms(self):
        return [{"pose": self.pose[a], "wrench": np.zeros(6), "q": np.zeros(7), "qd": np.zeros(7),
                 "gripper_opening": 0.08, "gripper_command": self.gripper[a], "grasp_point": 0.0} for a in ("left", "right")]

    def state(self):
        return p.state_block(self.cycle * 0.001, self.arms(), IDENTITY)

    def run(self):
        import zmq

        poller = zmq.Poller()
        poller.register(self.socket, zmq.POLLIN)
        while not self.stopping:
            if not poller.poll(50):
                continue
            identity, message = self.socket.recv_multipart()
            h = p.parse_header(message)
            self.received.append(h.type)
            if h.type == p.HELLO:
                reply = p.header(p.HELLO, self.session) + p.HELLO_INFO.pack(0.001, 0.5, self.lockstep) + self.state()
            elif h.type == p.STEP:
                values = p.COMMANDS.unpack_from(message, p.HEADER.size)
                self.pose["left"], self.pose["right"] = np.array(values[0:7]), np.array(values[8:15])
                self.gripper["left"], self.gripper["right"] = values[7], values[15]
                self.cycle = h.cycle
                reply = self.misbehave(h.cycle, p.header(p.STEP, self.session, h.cycle) + self.state())
            elif h.type == p.HOLD:
                reply = p.header(p.HOLD, self.session, h.cycle)
            else:
                reply = p.header(p.STATUS, self.session) + p.STATUS_BLOCK.pack(0, 0, 1, 0, *([0.0] * 14))
            if reply is not None:
                self.socket.send_multipart([identity, reply])

    def stop(self):
        self.stopping = True
        self.join(5)
        self.socket.close()
        self.context.term()


class DemonstratedGrasp:
    """A locator that grasps at the plan's demonstrated grasp pose (the truth on an unperturbed
    scene); `during(arm, spec)` runs first (a fault injected while the client looks)."""

    name = "demonstrated"

    def __init__(self, during=None):
        self.during = during

    def locate(self, arm, spec):
        if self.during is not None:
            self.during(arm, spec)
        return np.asarray(spec.grasp_pose, float)
